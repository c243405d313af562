# The built-in trap check (README "Running sessions") on this machine: the blackboard and its
# four agents, each a process of its own, restarted if it fails. The session ends with the
# blackboard, and dmu-launch exits with its code (0: the target is visible).
#   build/launcher/dmu-launch deploy/sessions/trap-local.yaml
name: trap-local
processes:
  - {name: blackboard, run: [dmu-blackboard, --builtin, trap-visibility]}
  - {name: attraction, run: [dmu-agent, attraction, --id, attraction],
     restart: {policy: on-failure, backoff: [0.2, 5], max_restarts: 20}}
  - {name: repulsion, run: [dmu-agent, repulsion, --id, repulsion],
     restart: {policy: on-failure, backoff: [0.2, 5], max_restarts: 20}}
  - {name: cone, run: [dmu-agent, head, --id, cone],
     restart: {policy: on-failure, backoff: [0.2, 5], max_restarts: 20}}
  - {name: visual, run: [dmu-agent, visibility, --id, visual],
     restart: {policy: on-failure, backoff: [0.2, 5], max_restarts: 20}}
stop_when: blackboard

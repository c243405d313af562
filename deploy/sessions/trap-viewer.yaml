# The built-in trap check to watch in the browser: dmu-viewer on http://127.0.0.1:8080/, the
# session in realtime at 20 ticks a second, held until Start is pressed in the page (as
# deploy/run-scenario.sh --viewer does). The viewer stops with the blackboard; for a last look
# at the end pose, make it stop_when: viewer and end the session with Ctrl-C.
#   build/launcher/dmu-launch deploy/sessions/trap-viewer.yaml
name: trap-viewer
processes:
  - {name: viewer, run: [dmu-viewer, --port, 8080, --quiet],
     restart: {policy: on-failure, backoff: [0.5, 5], max_restarts: 5}}
  - {name: blackboard,
     run: [dmu-blackboard, --builtin, trap-visibility, --mode, realtime, --tick-period, 0.05,
           --hold]}
  - {name: attraction, run: [dmu-agent, attraction, --id, attraction],
     restart: {policy: on-failure, backoff: [0.2, 5], max_restarts: 20}}
  - {name: repulsion, run: [dmu-agent, repulsion, --id, repulsion],
     restart: {policy: on-failure, backoff: [0.2, 5], max_restarts: 20}}
  - {name: cone, run: [dmu-agent, head, --id, cone],
     restart: {policy: on-failure, backoff: [0.2, 5], max_restarts: 20}}
  - {name: visual, run: [dmu-agent, visibility, --id, visual],
     restart: {policy: on-failure, backoff: [0.2, 5], max_restarts: 20}}
stop_when: blackboard

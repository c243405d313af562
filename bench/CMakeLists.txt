# Benchmarks. Built when DMU_BUILD_BENCH is ON (the default); run them with bench/run.

# Bare Fast DDS ping-pong in the blackboard's lockstep shape: the reference the blackboard's
# ticks/s are compared with. Depends on Fast DDS only (its own IDL), not on the project's libraries or dmu::dds.
dmu_idl_library(dmu_bench_pingpong dmu::bench_pingpong IDL baseline/pingpong.idl)
add_executable(dmu-bench-baseline baseline/main.cpp)
target_link_libraries(dmu-bench-baseline PRIVATE dmu::bench_pingpong dmu::common Threads::Threads dmu::warnings)

# The collision criterion against FCL's own all-contacts query, and its 3-DOF gradient against
# a naive loop of 7 criteria (bench/collision). A small harness of its own (medians of
# interleaved rounds); depends on dmu::model (and through it FCL and Eigen).
add_executable(dmu-bench-collision collision/main.cpp)
target_link_libraries(dmu-bench-collision PRIVATE dmu::model dmu::warnings)

# Path planning on the OMPL.app scenes: RRTConnect alone against the guide's planner (plan_path
# with its defaults), bench/planning. Slow (minutes): not a test; PARTS=planning bench/run.
add_executable(dmu-bench-planning planning/main.cpp)
target_link_libraries(dmu-bench-planning PRIVATE dmu::planning dmu::scenario CLI11::CLI11 dmu::warnings)
target_compile_definitions(dmu-bench-planning PRIVATE DMU_OMPL_DIR="${DMU_OMPL_DIR}")

# The guide agent in whole sessions (in-process, the real session loop and agents) on the
# OMPL.app scenes and the blocked variants, beside RRTConnect alone: bench/guide. Slow (many
# minutes): not a test; PARTS=guide bench/run.
add_executable(dmu-bench-guide guide/main.cpp)
target_link_libraries(dmu-bench-guide PRIVATE dmu::session dmu::agents dmu::planning dmu::scenario yaml-cpp
  CLI11::CLI11 dmu::warnings)
target_compile_definitions(dmu-bench-guide PRIVATE DMU_OMPL_DIR="${DMU_OMPL_DIR}"
  DMU_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")

add_executable(dmu-blackboard main.cpp)
target_link_libraries(dmu-blackboard PRIVATE dmu::report dmu::session dmu::common dmu::verify dmu::dds CLI11::CLI11
  dmu::warnings)
install(TARGETS dmu-blackboard)

# dmu-journal: a session's journal as text and CSV (export, analysis, where a resume would go on).
add_executable(dmu-journal journal_main.cpp)
target_link_libraries(dmu-journal PRIVATE dmu::session dmu::common CLI11::CLI11 dmu::warnings)
install(TARGETS dmu-journal RUNTIME DESTINATION bin)

add_executable(talus_app main.cpp model_commands.cpp analysis_commands.cpp compare_commands.cpp calibrate_command.cpp)
set_target_properties(talus_app PROPERTIES OUTPUT_NAME talus)
target_compile_options(talus_app PRIVATE ${TALUS_WARNINGS})
target_link_libraries(talus_app PRIVATE talus CLI11::CLI11)

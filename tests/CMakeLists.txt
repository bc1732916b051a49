find_package(GTest REQUIRED)

add_library(talus_test_support INTERFACE)
target_include_directories(talus_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(talus_test_support INTERFACE talus GTest::gtest GTest::gtest_main)
target_compile_definitions(talus_test_support INTERFACE TALUS_EXE="$<TARGET_FILE:talus_app>"
                           TALUS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

file(GLOB unit_sources CONFIGURE_DEPENDS unit/*.cpp)
add_executable(talus_unit_tests ${unit_sources})
target_link_libraries(talus_unit_tests PRIVATE talus_test_support)
target_compile_options(talus_unit_tests PRIVATE ${TALUS_WARNINGS})
add_dependencies(talus_unit_tests talus_app)
add_test(NAME unit COMMAND talus_unit_tests)
set_tests_properties(unit PROPERTIES LABELS "unit")

file(GLOB validation_sources CONFIGURE_DEPENDS validation/*.cpp)
add_executable(talus_validation_tests ${validation_sources})
target_link_libraries(talus_validation_tests PRIVATE talus_test_support)
target_compile_options(talus_validation_tests PRIVATE ${TALUS_WARNINGS})
add_dependencies(talus_validation_tests talus_app)
# Long cases are named *Long*: `make test` skips them, `make test-all` runs them.
add_test(NAME validation COMMAND talus_validation_tests --gtest_filter=-*Long*)
set_tests_properties(validation PROPERTIES LABELS "validation")
add_test(NAME validation_long COMMAND talus_validation_tests --gtest_filter=*Long*)
set_tests_properties(validation_long PROPERTIES LABELS "long")

# Robustness: the program as a careless user, a fuzzer and a failing machine meet it (issue 17).
# Not under the sanitizers (hundreds of runs); *Long* cases only in `make test-all`.
file(GLOB robustness_sources CONFIGURE_DEPENDS robustness/*.cpp)
add_executable(talus_robustness_tests ${robustness_sources})
target_link_libraries(talus_robustness_tests PRIVATE talus_test_support)
target_compile_options(talus_robustness_tests PRIVATE ${TALUS_WARNINGS})
add_dependencies(talus_robustness_tests talus_app)
add_test(NAME robustness COMMAND talus_robustness_tests --gtest_filter=-*Long*)
set_tests_properties(robustness PROPERTIES LABELS "robustness")
add_test(NAME robustness_long COMMAND talus_robustness_tests --gtest_filter=*Long*)
set_tests_properties(robustness_long PROPERTIES LABELS "long")

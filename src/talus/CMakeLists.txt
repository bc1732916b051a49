if(TALUS_CUDA)
  add_library(talus_cuda STATIC backend/cuda/contact_kernels.cu)
  target_include_directories(talus_cuda PUBLIC ${PROJECT_SOURCE_DIR}/src)
  set_target_properties(talus_cuda PROPERTIES CUDA_ARCHITECTURES "${TALUS_CUDA_ARCH}" POSITION_INDEPENDENT_CODE ON)
  target_compile_options(talus_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--expt-relaxed-constexpr -Xcompiler=-Wall>)
  target_link_libraries(talus_cuda PUBLIC CUDA::cudart)
endif()

add_library(talus
  core/units.cpp
  core/error.cpp
  core/log.cpp
  core/progress.cpp
  geometry/mesh.cpp
  geometry/attitude.cpp
  terrain/raster.cpp
  terrain/heightfield.cpp
  terrain/polygon.cpp
  terrain/deposit.cpp
  dem/particles.cpp
  dem/walls.cpp
  dem/solver.cpp
  dem/damping.cpp
  scenario/toml_reader.cpp
  scenario/scenario.cpp
  scenario/region.cpp
  scenario/fill.cpp
  scenario/build.cpp
  scenario/default_scenario.cpp
  scenario/resolved.cpp
  io/vtk.cpp
  io/json.cpp
  io/run.cpp
  stability/strength_reduction.cpp
  calibrate/lab_tests.cpp
  friction/law.cpp
)
target_include_directories(talus PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_BINARY_DIR}/generated)
target_compile_options(talus PRIVATE ${TALUS_WARNINGS})
target_link_libraries(talus PUBLIC OpenMP::OpenMP_CXX fmt::fmt spdlog::spdlog PkgConfig::TOMLPP GDAL::GDAL)
target_compile_definitions(talus PUBLIC TALUS_VERSION="${PROJECT_VERSION}")
if(TALUS_CUDA)
  target_compile_definitions(talus PUBLIC TALUS_HAVE_CUDA=1)
  target_link_libraries(talus PUBLIC talus_cuda)
endif()
execute_process(COMMAND git -C ${PROJECT_SOURCE_DIR} rev-parse --short HEAD
                OUTPUT_VARIABLE TALUS_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/core/build_info.hpp.in ${PROJECT_BINARY_DIR}/generated/talus/build_info.hpp @ONLY)

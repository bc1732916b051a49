cmake_minimum_required(VERSION 3.25)
project(talus VERSION 0.1.0 LANGUAGES CXX)

option(TALUS_CUDA "Compile the kernels with nvcc (CUDA backend)" OFF)
option(TALUS_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(TALUS_TESTS "Build the tests" ON)
option(TALUS_BENCH "Build the micro-benchmarks" ON)
set(TALUS_CUDA_ARCH "90" CACHE STRING "CUDA architectures for -DTALUS_CUDA=ON")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

if(TALUS_CUDA)
  set(CMAKE_CUDA_ARCHITECTURES ${TALUS_CUDA_ARCH})
  enable_language(CUDA)
  # CMake 3.25 predates nvcc 13 and knows no flag for its C++20: without this, nvcc compiles
  # the kernels at its default (C++17) and the headers' concepts do not parse. The standard is
  # set only after enable_language: the compiler probe inside it would otherwise ask for a
  # CUDA20 dialect that CMake cannot name yet, and fail on a clean build directory.
  if(NOT CMAKE_CUDA20_STANDARD_COMPILE_OPTION)
    set(CMAKE_CUDA20_STANDARD_COMPILE_OPTION "-std=c++20")
    set(CMAKE_CUDA20_EXTENSION_COMPILE_OPTION "-std=c++20")
  endif()
  set(CMAKE_CUDA_STANDARD 20)
  set(CMAKE_CUDA_STANDARD_REQUIRED ON)
  find_package(CUDAToolkit REQUIRED)
endif()
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(CLI11 REQUIRED)
find_package(GDAL REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
# Open MPI (libopenmpi-dev): talus calibrate spreads its points over mpirun's ranks. Without it
# the build still works, and calibrate runs its points in local worker processes only.
find_package(MPI COMPONENTS CXX)

set(TALUS_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
# sqrt without errno: no branch after every square root in the contact loop (results unchanged).
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fno-math-errno>)
# No implicit contraction of a * b + c into a fused multiply-add: which products GCC fuses
# depends on how the code is shaped and inlined, so moving a loop into a functor changed the
# results in the last bits (and chaotic runs after that). With contraction off, the results
# depend only on the source's expressions, restructurings keep them bit for bit, and host and
# device (nvcc --fmad=false) agree; where a fused multiply-add pays, write std::fma.
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off> $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
# Floating-point exceptions are never trapped: selects may compute both sides, so loops with
# conditions (the friction laws) vectorize. The generated code changes, so results may differ
# from a build without it in the last bits (as between compilers); each build is deterministic.
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fno-trapping-math>)
# Vector instructions: the build machine's level, x86-64-v4 (AVX-512 F/BW/CD/DQ/VL, 32 vector
# registers: the friction laws' update loop runs 1.3x faster than with v3, bench/RESULTS.md) or
# x86-64-v3 (AVX2, FMA); "generic" for a portable binary. Results are deterministic for a given
# build and thread count either way.
set(TALUS_ARCH "auto" CACHE STRING "auto | generic | any -march value")
if(TALUS_ARCH STREQUAL "auto")
  set(TALUS_ARCH "generic")
  if(EXISTS /proc/cpuinfo)
    file(READ /proc/cpuinfo _cpuinfo)
    if(_cpuinfo MATCHES " avx2 " AND _cpuinfo MATCHES " fma " AND _cpuinfo MATCHES " bmi2 ")
      set(TALUS_ARCH "x86-64-v3")
      if(_cpuinfo MATCHES " avx512f " AND _cpuinfo MATCHES " avx512bw " AND _cpuinfo MATCHES " avx512cd "
         AND _cpuinfo MATCHES " avx512dq " AND _cpuinfo MATCHES " avx512vl ")
        set(TALUS_ARCH "x86-64-v4")
      endif()
    endif()
  endif()
endif()
if(NOT TALUS_ARCH STREQUAL "generic")
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-march=${TALUS_ARCH}>)
endif()
message(STATUS "talus: -march=${TALUS_ARCH}")
if(TALUS_SANITIZE)
  # -O1, as the sanitizers' authors advise: the unit tests ran 525 s at -O0 on CI's 2 cores.
  add_compile_options(-O1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(src/talus)
add_subdirectory(apps/talus)
if(TALUS_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TALUS_BENCH)
  add_subdirectory(bench)
endif()

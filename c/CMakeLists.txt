# forceimpedance C99 core: the laws of the Python package forceimpedance as plain C.
#
#   cmake -S c -B build/c && cmake --build build/c -j && ctest --test-dir build/c
#
# Targets: forceimpedance (shared library), forceimpedance_static, and with FIC_TESTING the
# ctest tests (C and C++17), their sanitizer builds (FIC_SANITIZE), and fic_testing, the
# shared library the Python equivalence tests and benchmarks load with cffi (the core plus a
# batch and a timing loop).
cmake_minimum_required(VERSION 3.16)
project(forceimpedance_core VERSION 0.1.0 LANGUAGES C CXX)

option(FIC_TESTING "build the tests and the cffi test library" ON)
option(FIC_SANITIZE "build the tests a second time with -fsanitize=address,undefined" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "build type" FORCE)
endif()

# One source per law (what a law's C twin adds: its file here and its header).
set(FIC_LAWS force_impedance impedance force_pi hybrid parallel force_tracking
    force_impedance_adaptive)
set(FIC_SOURCES src/common.c)
foreach(law IN LISTS FIC_LAWS)
  list(APPEND FIC_SOURCES src/${law}.c)
endforeach()

# -ffp-contract=off: no fused multiply-add, the bit-exact build (the numba kernels fuse none).
set(FIC_C_FLAGS -std=c99 -Wall -Wextra -pedantic -Wvla -Werror -ffp-contract=off)
set(FIC_CXX_FLAGS -std=c++17 -Wall -Wextra -pedantic -Werror -ffp-contract=off)
# the sanitizer build at -O0 (after the build type's -O3: the last -O counts; faster to build)
set(FIC_SAN_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer -O0)

add_library(fic_objects OBJECT ${FIC_SOURCES})
target_include_directories(fic_objects PUBLIC include)
target_compile_options(fic_objects PRIVATE ${FIC_C_FLAGS})
# one translation unit (a unity build: faster to compile; the same doubles, since nothing
# is contracted or reassociated)
set_target_properties(fic_objects PROPERTIES POSITION_INDEPENDENT_CODE ON UNITY_BUILD ON)

add_library(forceimpedance SHARED $<TARGET_OBJECTS:fic_objects>)
target_include_directories(forceimpedance PUBLIC include)
target_link_libraries(forceimpedance PRIVATE m)

add_library(forceimpedance_static STATIC $<TARGET_OBJECTS:fic_objects>)
target_include_directories(forceimpedance_static PUBLIC include)
target_link_libraries(forceimpedance_static PUBLIC m)

if(FIC_TESTING)
  enable_testing()
  # the cffi library of tests/test_c_core.py and benchmarks/bench_c_core.py
  add_library(fic_testing SHARED $<TARGET_OBJECTS:fic_objects> tests/fic_testing.c)
  target_include_directories(fic_testing PRIVATE include tests)
  target_compile_options(fic_testing PRIVATE ${FIC_C_FLAGS})
  target_link_libraries(fic_testing PRIVATE m)

  set(variants plain)
  if(FIC_SANITIZE)
    list(APPEND variants asan)
    add_library(fic_objects_asan OBJECT ${FIC_SOURCES})
    target_include_directories(fic_objects_asan PUBLIC include)
    target_compile_options(fic_objects_asan PRIVATE ${FIC_C_FLAGS} ${FIC_SAN_FLAGS})
    set_target_properties(fic_objects_asan PROPERTIES UNITY_BUILD ON)
  endif()
  foreach(variant IN LISTS variants)
    if(variant STREQUAL "plain")
      set(suffix "")
      set(objects fic_objects)
      set(san -O1) # the test's own code needs no -O3 (the core's objects have it)
    else()
      set(suffix "_asan")
      set(objects fic_objects_asan)
      set(san ${FIC_SAN_FLAGS})
    endif()
    add_executable(test_laws${suffix} tests/test_laws.c $<TARGET_OBJECTS:${objects}>)
    target_include_directories(test_laws${suffix} PRIVATE include)
    target_compile_options(test_laws${suffix} PRIVATE ${FIC_C_FLAGS} ${san})
    target_link_options(test_laws${suffix} PRIVATE ${san})
    target_link_libraries(test_laws${suffix} PRIVATE m)
    add_test(NAME laws${suffix} COMMAND test_laws${suffix})
  endforeach()
  # the C++17 wrapper (header-only: compiled once, on the plain objects)
  add_executable(test_cpp tests/test_cpp.cpp $<TARGET_OBJECTS:fic_objects>)
  target_include_directories(test_cpp PRIVATE include)
  target_compile_options(test_cpp PRIVATE ${FIC_CXX_FLAGS} -O1)
  target_link_libraries(test_cpp PRIVATE m)
  add_test(NAME cpp_wrapper COMMAND test_cpp)
endif()

# PMCAL_SANITIZE / PMCAL_FUZZ: compile every target (libraries, plugins loaded by dlopen,
# tests) with the same sanitizer flags, so that ASan sees every allocation and UBSan every
# check; the fuzz targets add -fsanitize=fuzzer at link time (fuzz/CMakeLists.txt).
if(PMCAL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PMCAL_FUZZ needs clang (libFuzzer): configure with "
                        "-DCMAKE_CXX_COMPILER=clang++-16")
  endif()
  set(PMCAL_SANITIZE ON)
endif()
if(PMCAL_SANITIZE)
  # -O1 with frame pointers: readable stacks at a tolerable speed.
  set(pmcal_sanitize_flags -fsanitize=address,undefined -fno-omit-frame-pointer)
  if(PMCAL_FUZZ)
    # Coverage instrumentation for libFuzzer in every library the targets reach.
    list(APPEND pmcal_sanitize_flags -fsanitize=fuzzer-no-link)
  endif()
  add_compile_options(${pmcal_sanitize_flags} -O1 -g1)
  add_link_options(-fsanitize=address,undefined)
endif()

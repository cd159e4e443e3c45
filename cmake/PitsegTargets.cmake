# Shared target settings: one place for warnings and sanitizers.

# Strict warnings, as errors, on one target (never on third-party code).
function(pitseg_target_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
    -Woverloaded-virtual -Wconversion -Wsign-conversion -Wdouble-promotion
    -Wformat=2 -Wimplicit-fallthrough -Werror)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wduplicated-cond -Wlogical-op -Wuseless-cast)
  endif()
endfunction()

# PITSEG_SANITIZE=address,undefined (or thread) instruments every target of the build.
macro(pitseg_apply_sanitizers)
  if(PITSEG_SANITIZE)
    add_compile_options(-fsanitize=${PITSEG_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
    add_link_options(-fsanitize=${PITSEG_SANITIZE})
    # GCC's -Wtsan says ThreadSanitizer cannot model std::atomic_thread_fence, which Boost.Asio's
    # fenced blocks use: a statement about TSan's coverage, not about our code, and as an error it
    # stops every TSan build that includes Asio. Our own code uses no fences (drivers/src/publish).
    if(PITSEG_SANITIZE MATCHES "thread" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      add_compile_options(-Wno-tsan)
    endif()
  endif()
endmacro()

# A pitseg library: sources, public include dir, warnings.
function(pitseg_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  add_library(pitseg::${name} ALIAS ${name})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  pitseg_target_warnings(${name})
endfunction()

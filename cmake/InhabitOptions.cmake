# Compiler settings shared by every target the project writes (not by generated code).

if(INHABIT_SANITIZE)
  # Applied globally so that every object, including generated IDL code, is instrumented.
  # No vptr check: CGAL's arrangement iterators static_cast DCEL records to their derived face
  # type by design (Arrangement_2_iterators.h), which UBSan reports on every Boolean operation.
  # Our code has no downcasts for it to guard.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=vptr)
  # GCC 12's -Wmaybe-uninitialized gives false positives inside libstdc++ and CGAL headers when
  # sanitizers instrument them (std::pair, std::function); the ci preset keeps the warning.
  add_compile_options($<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# inhabit_target_defaults(<target>): warnings (and -Werror in CI) for code we own.
function(inhabit_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(INHABIT_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# inhabit_library(<name> SOURCES ... DEPS ... PRIVATE_DEPS ...): a library with its public
# headers in <dir>/include/inhabit/<part>/ and nothing else exported.
function(inhabit_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} ${ARG_SOURCES})
  add_library(inhabit::${name} ALIAS ${name})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  inhabit_target_defaults(${name})
endfunction()

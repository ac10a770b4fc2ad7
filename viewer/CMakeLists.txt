# viewer/: the self-contained HTML viewer. three.js comes from the npm registry at build time
# (package-lock.json pins it), esbuild bundles src/app.js with it into one script, and that script
# is compiled into inhabit_viewer, which writes pages that need no network and no build tree.
find_program(NPM npm)
find_program(NODE node)
if(NOT NPM OR NOT NODE)
  message(FATAL_ERROR "node and npm are needed to bundle the viewer: run docker/install-deps.sh")
endif()

set(work ${CMAKE_CURRENT_BINARY_DIR}/js)
configure_file(package.json ${work}/package.json COPYONLY)
configure_file(package-lock.json ${work}/package-lock.json COPYONLY)
configure_file(src/app.js ${work}/src/app.js COPYONLY)
add_custom_command(
  OUTPUT ${work}/node_modules/.installed
  COMMAND ${NPM} ci --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${work}/node_modules/.installed
  WORKING_DIRECTORY ${work}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "npm ci (three.js, esbuild, the viewer's test tools)"
  VERBATIM)
add_custom_command(
  OUTPUT ${work}/viewer.js
  COMMAND ${work}/node_modules/.bin/esbuild src/app.js --bundle --minify --format=iife --target=es2020
          --log-level=warning --outfile=viewer.js
  WORKING_DIRECTORY ${work}
  DEPENDS ${work}/node_modules/.installed ${CMAKE_CURRENT_SOURCE_DIR}/src/app.js
  COMMENT "esbuild: bundle the viewer with three.js"
  VERBATIM)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DSCRIPT=${work}/viewer.js -DPAGE=${CMAKE_CURRENT_SOURCE_DIR}/src/page.html
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cpp -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${work}/viewer.js ${CMAKE_CURRENT_SOURCE_DIR}/src/page.html ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "embed the viewer into inhabit_viewer"
  VERBATIM)

inhabit_library(inhabit_viewer
  SOURCES src/viewer.cpp ${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cpp
  DEPS inhabit_motion inhabit_geometry
  PRIVATE_DEPS fmt::fmt nlohmann_json::nlohmann_json)
# For the viewer's own tests (node): where its node_modules are.
set(INHABIT_VIEWER_JS_DIR ${work} PARENT_SCOPE)

add_executable(inhabit-view tools/view_main.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib) # Debian: libcpp-httplib-dev
target_link_libraries(inhabit-view PRIVATE inhabit_viewer inhabit_motion inhabit_geometry inhabit_client
  PkgConfig::HTTPLIB CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
target_compile_definitions(inhabit-view PRIVATE INHABIT_SOURCE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
inhabit_target_defaults(inhabit-view)

if(INHABIT_BUILD_TESTS)
  # A page and a .glb from a real walk in the bundled room, then: the Khronos validator on the .glb,
  # and the page in headless Chromium (skipped, exit 77, when Chromium is not installed).
  foreach(script validate_glb.mjs viewer_test.mjs live_test.mjs)
    configure_file(test/${script} ${work}/test/${script} COPYONLY)
  endforeach()
  set(out ${CMAKE_BINARY_DIR}/viewer-test)
  add_test(NAME viewer.write
           COMMAND inhabit-view --scene ${PROJECT_SOURCE_DIR}/data/scenes/living_room.json --walk 3,0.4:5.5,4.5
                   -o ${out}/view.html --glb ${out}/view.glb --svg ${out}/view.svg)
  set_tests_properties(viewer.write PROPERTIES FIXTURES_SETUP viewer_files LABELS viewer)
  add_test(NAME viewer.gltf_validator COMMAND ${NODE} test/validate_glb.mjs ${out}/view.glb WORKING_DIRECTORY ${work})
  add_test(NAME viewer.chromium COMMAND ${NODE} test/viewer_test.mjs ${out}/view.html ${out}/screenshot.png
           WORKING_DIRECTORY ${work})
  set_tests_properties(viewer.gltf_validator viewer.chromium PROPERTIES FIXTURES_REQUIRED viewer_files LABELS viewer)
  set_tests_properties(viewer.chromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180)
  # The live bridge: inhabitd, inhabit-view --live and the inhabit CLI as processes, the page in Chromium.
  # Domain 232: the service tests take theirs from 100-229.
  add_test(NAME viewer.live COMMAND ${NODE} test/live_test.mjs ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
           ${PROJECT_SOURCE_DIR}/data/scenes/living_room.json 232 WORKING_DIRECTORY ${work})
  set_tests_properties(viewer.live PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 240 LABELS viewer RUN_SERIAL TRUE)
endif()

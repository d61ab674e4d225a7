# The browser replay (itasc view): the page's bundle, built from npm packages at build time.
#
#   npm ci (package-lock.json) into ${ITASC_VIEWER_DIR}, once per build tree, then esbuild
#   bundles src/main.js (three, urdf-loader) into ${ITASC_VIEWER_DIR}/viewer.js, which
#   `itasc view` inlines into view.html. Nothing built is kept in git.
#
# Included from the top-level CMakeLists.txt when ITASC_VIEWER_ENABLED (npm and node found, the
# registry reachable or the packages already installed in this build tree).

include(GNUInstallDirs)  # (the top level includes it after this directory)
set(_src ${CMAKE_CURRENT_SOURCE_DIR})
set(_dir ${ITASC_VIEWER_DIR})
file(GLOB _sources CONFIGURE_DEPENDS ${_src}/src/*.js ${_src}/test/*.mjs)

# One npm ci per build tree, rerun only when the lockfile changes.
add_custom_command(
  OUTPUT ${_dir}/node_modules/.itasc-npm-ci.stamp
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_dir}
  COMMAND ${CMAKE_COMMAND} -E copy ${_src}/package.json ${_src}/package-lock.json ${_dir}/
  COMMAND ${ITASC_NPM_EXECUTABLE} ci --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${_dir}/node_modules/.itasc-npm-ci.stamp
  DEPENDS ${_src}/package.json ${_src}/package-lock.json
  WORKING_DIRECTORY ${_dir}
  COMMENT "viewer: npm ci (three, urdf-loader, esbuild, puppeteer-core from package-lock.json)"
  VERBATIM)

# The sources next to node_modules, so that bare imports resolve there; then the bundle.
add_custom_command(
  OUTPUT ${_dir}/viewer.js
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${_src}/src ${_dir}/src
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${_src}/test ${_dir}/test
  COMMAND ${_dir}/node_modules/.bin/esbuild ${_dir}/src/main.js --bundle --minify
          --format=iife --target=es2020 --legal-comments=eof --log-level=warning --outfile=${_dir}/viewer.js
          --alias:three/examples/jsm/loaders/STLLoader.js=./src/no_meshes.js
          --alias:three/examples/jsm/loaders/ColladaLoader.js=./src/no_meshes.js
  DEPENDS ${_dir}/node_modules/.itasc-npm-ci.stamp ${_sources}
  WORKING_DIRECTORY ${_dir}
  COMMENT "viewer: esbuild src/main.js -> viewer.js"
  VERBATIM)

add_custom_target(itasc_viewer ALL DEPENDS ${_dir}/viewer.js)
install(FILES ${_dir}/viewer.js DESTINATION ${CMAKE_INSTALL_DATADIR}/itasc/viewer)

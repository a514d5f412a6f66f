# The web HMI and the TypeScript client (issue 18; docs/hmi.md):
#   1. scripts/gen-ts.sh: the TypeScript of d2delta.v1 (buf + protoc-gen-es)
#      into ${CMAKE_BINARY_DIR}/ts/gen (never committed);
#   2. tsc --noEmit (strict) of client/ts (its browser part without Node's
#      types, then all of it with them) and web/ against that code;
#   3. web/build.mjs: esbuild bundles the HMI into ${CMAKE_BINARY_DIR}/web
#      (index.html, app.js and its chunks, app.css), d2deltad's default web
#      root; installed to share/d2delta/web;
#   4. client/ts/package.cmake: the npm package @d2delta/client and its
#      compiled examples.
# Each step reruns only when its inputs changed. Needs node and the npm
# packages of package-lock.json (scripts/common.sh ensure_npm runs npm ci);
# without them the HMI is left out with a message (the container's build
# stage: the image gets the bundle built on the host).
find_program(D2DELTA_NODE node)
set(_node_modules ${PROJECT_SOURCE_DIR}/node_modules)
set(_tsc ${_node_modules}/.bin/tsc)
if(NOT D2DELTA_NODE OR NOT EXISTS ${_node_modules}/.bin/esbuild OR NOT EXISTS ${_tsc}
   OR NOT EXISTS ${_node_modules}/.bin/protoc-gen-es)
  message(STATUS "d2delta: the web HMI is not built: node or the npm packages "
    "are missing (scripts/install-deps.sh, then npm ci at the repository root; "
    "or -DD2DELTA_BUILD_WEB=OFF)")
  return()
endif()

set(_gen ${CMAKE_BINARY_DIR}/ts/gen)
set(_web_out ${CMAKE_BINARY_DIR}/web)
set(_googleapis /usr/share/gocode/src/github.com/gogo/googleapis)

# A build tree outside the repository finds the npm packages through a link
# (node's and tsc's module resolution walk up from the generated files).
file(RELATIVE_PATH _rel ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
if(_rel MATCHES "^\\.\\.")
  file(CREATE_LINK ${_node_modules} ${CMAKE_BINARY_DIR}/node_modules SYMBOLIC)
endif()

file(GLOB _protos CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/proto/d2delta/v1/*.proto)
add_custom_command(
  OUTPUT ${_gen}/stamp
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/gen-ts.sh ${_gen}
  COMMAND ${CMAKE_COMMAND} -E touch ${_gen}/stamp
  DEPENDS ${_protos} ${_googleapis}/google/rpc/status.proto
          ${_googleapis}/google/rpc/error_details.proto
          ${PROJECT_SOURCE_DIR}/client/ts/buf.gen.yaml
          ${PROJECT_SOURCE_DIR}/scripts/gen-ts.sh ${PROJECT_SOURCE_DIR}/package-lock.json
  COMMENT "Generating TypeScript for d2delta.v1 (protoc-gen-es)"
  VERBATIM)
# One target owns the generation: the bundle, the type check and the npm
# package all read it, and a Makefile build copies a custom command into
# every target that lists its output, so without this two of them ran
# gen-ts.sh at once under -j2, one deleting the tree the other compiled
# (a clean-clone CI run failed with "Cannot find module '@d2delta/gen/...'").
add_custom_target(d2delta_ts_gen DEPENDS ${_gen}/stamp)

# The committed tsconfigs point "@d2delta/gen/*" at build/ts/gen; these,
# written only when they change, point it at this build's.
foreach(project client client-node web)
  if(project STREQUAL "web")
    set(_dir ${PROJECT_SOURCE_DIR}/web)
  else()
    set(_dir ${PROJECT_SOURCE_DIR}/client/ts)
  endif()
  if(project STREQUAL "client-node")
    set(_base ${_dir}/tsconfig.node.json)
  else()
    set(_base ${_dir}/tsconfig.json)
  endif()
  file(CONFIGURE OUTPUT ${CMAKE_BINARY_DIR}/ts/tsconfig.${project}.json CONTENT
"{
  \"extends\": \"${_base}\",
  \"compilerOptions\": {
    \"paths\": {
      \"@d2delta/client\": [\"${PROJECT_SOURCE_DIR}/client/ts/src/index.ts\"],
      \"@d2delta/gen/*\": [\"${_gen}/*\"]
    }
  },
  \"include\": [\"${_dir}/src/**/*.ts\"]
}
")
endforeach()

file(GLOB _client_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/client/ts/src/*.ts)
file(GLOB _web_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.ts)
add_custom_command(
  OUTPUT ${CMAKE_BINARY_DIR}/ts/typecheck.stamp
  COMMAND ${_tsc} -p ${CMAKE_BINARY_DIR}/ts/tsconfig.client.json
  COMMAND ${_tsc} -p ${CMAKE_BINARY_DIR}/ts/tsconfig.client-node.json
  COMMAND ${_tsc} -p ${CMAKE_BINARY_DIR}/ts/tsconfig.web.json
  COMMAND ${CMAKE_COMMAND} -E touch ${CMAKE_BINARY_DIR}/ts/typecheck.stamp
  DEPENDS ${_gen}/stamp ${_client_sources} ${_web_sources}
          ${PROJECT_SOURCE_DIR}/client/ts/tsconfig.json ${PROJECT_SOURCE_DIR}/client/ts/tsconfig.node.json
          ${CMAKE_CURRENT_SOURCE_DIR}/tsconfig.json ${CMAKE_BINARY_DIR}/ts/tsconfig.client.json
          ${CMAKE_BINARY_DIR}/ts/tsconfig.client-node.json ${CMAKE_BINARY_DIR}/ts/tsconfig.web.json
  COMMENT "Type-checking client/ts and web (tsc --strict --noEmit)"
  VERBATIM)
add_custom_target(d2delta_ts_typecheck DEPENDS ${CMAKE_BINARY_DIR}/ts/typecheck.stamp)
add_dependencies(d2delta_ts_typecheck d2delta_ts_gen)

# The bundle after the type check: a type error fails the build.
add_custom_command(
  OUTPUT ${_web_out}/index.html ${_web_out}/app.js ${_web_out}/app.css
  COMMAND ${D2DELTA_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${_web_out} ${_gen}
  DEPENDS ${CMAKE_BINARY_DIR}/ts/typecheck.stamp ${_gen}/stamp ${_client_sources} ${_web_sources}
          ${CMAKE_CURRENT_SOURCE_DIR}/index.html ${CMAKE_CURRENT_SOURCE_DIR}/app.css
          ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${PROJECT_SOURCE_DIR}/package-lock.json
  COMMENT "Bundling the web HMI into ${_web_out} (esbuild)"
  VERBATIM)
add_custom_target(d2delta_web ALL
  DEPENDS ${_web_out}/index.html ${_web_out}/app.js ${_web_out}/app.css)
# The type check's stamp is the bundle's input too: same reason as above.
add_dependencies(d2delta_web d2delta_ts_typecheck)

include(${PROJECT_SOURCE_DIR}/client/ts/package.cmake)

install(DIRECTORY ${_web_out}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/d2delta/web)

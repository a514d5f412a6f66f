# The wheel ships no top-level `google` package (docs/dev/design.md, "The
# Python SDK 1.0"): a consumer that also has
# googleapis-common-protos would get overwritten files, or "File already
# exists in database" when both copies register google/rpc/status.proto.
# So the generated google/rpc modules move into d2delta/_google_rpc, and
# the one generated module that imports them (calibration_service, whose
# proto imports google/rpc/status.proto) imports them through d2delta._rpc,
# which prefers the environment's google.rpc and falls back to ours.
#   cmake -DGENERATED=<protoc output dir> -DPACKAGE=<build/python>
#         -DTYPED=<ON: the .pyi were generated too> -P this
set(private ${PACKAGE}/d2delta/_google_rpc)
file(MAKE_DIRECTORY ${private})
set(exts py)
if(TYPED)
  list(APPEND exts pyi)
endif()
foreach(name status error_details)
  foreach(ext ${exts})
    file(READ ${GENERATED}/google/rpc/${name}_pb2.${ext} text)
    if(ext STREQUAL "pyi")
      # Type stubs name each other by module path: keep them pointing here.
      # (Not in the .py: its serialized descriptor must stay as it is.)
      string(REPLACE "google.rpc." "d2delta._google_rpc." text "${text}")
    endif()
    file(WRITE ${private}/${name}_pb2.${ext} "${text}")
  endforeach()
endforeach()
file(WRITE ${private}/__init__.py
  "\"\"\"google/rpc status and error details, generated for d2delta's own use\n(d2delta._rpc picks the environment's google.rpc first).\"\"\"\n")

set(module ${PACKAGE}/d2delta/v1/calibration_service_pb2)
file(READ ${module}.py text)
string(REPLACE "from google.rpc import status_pb2"
               "from d2delta._rpc import status_pb2" rewritten "${text}")
if(rewritten STREQUAL text)
  message(FATAL_ERROR "${module}.py: no google.rpc import to rewrite")
endif()
file(WRITE ${module}.py "${rewritten}")
if(TYPED)
  file(READ ${module}.pyi text)
  string(REPLACE "google.rpc.status_pb2" "d2delta._google_rpc.status_pb2"
         text "${text}")
  file(WRITE ${module}.pyi "${text}")
endif()

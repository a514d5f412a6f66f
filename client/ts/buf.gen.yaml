# TypeScript messages and service descriptors of d2delta.v1 (and the
# google.rpc details its errors carry) for @d2delta/client and the web HMI,
# by the protoc-gen-es of the project's node_modules (scripts/gen-ts.sh puts
# it on PATH and gives buf the module and the output directory).
version: v2
plugins:
  - local: protoc-gen-es
    out: .
    opt:
      - target=ts
      - import_extension=js

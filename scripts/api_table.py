#!/usr/bin/env python3
"""Prints the method table of docs/api.md ("Every method") from the protos:
least role, lease, call kind, side effects, request_id. A Python test
(tests/python/test_security.py) checks that the docs hold this very table.

    PYTHONPATH=build/python /usr/bin/python3 scripts/api_table.py
"""

from google.protobuf import descriptor_pb2

from d2delta.v1 import (access_pb2, calibration_service_pb2, cell_service_pb2,
                        debug_service_pb2, kinematics_service_pb2,
                        motion_service_pb2, robot_service_pb2,
                        workspace_service_pb2)

MODULES = [robot_service_pb2, kinematics_service_pb2, workspace_service_pb2,
           motion_service_pb2, debug_service_pb2, calibration_service_pb2,
           cell_service_pb2]
# Lease needs that the request's fields do not tell.
LEASE = {"SetSpeedOverride": "to raise it", "RenewLease": "its own",
         "ReleaseLease": "its own", "Jog": "yes (first message)"}


def table():
    lines = ["| method | least role | lease | kind | side effects | "
             "request_id |", "|---|---|---|---|---|---|"]
    for module in MODULES:
        for service in module.DESCRIPTOR.services_by_name.values():
            for m in service.methods:
                options = m.GetOptions()
                role = access_pb2.Role.Name(
                    options.Extensions[access_pb2.minimum_role])
                pure = (options.idempotency_level ==
                        descriptor_pb2.MethodOptions.NO_SIDE_EFFECTS)
                kind = {(False, False): "unary",
                        (True, False): "client stream",
                        (False, True): "server stream",
                        (True, True): "bidi stream"}[
                            (m.client_streaming, m.server_streaming)]
                fields = m.input_type.fields_by_name
                lease = LEASE.get(m.name,
                                  "yes" if "lease_id" in fields else "")
                lines.append(
                    f"| `{service.name}.{m.name}` | "
                    f"{role[len('ROLE_'):].lower()} | {lease} | {kind} | "
                    f"{'none (GET)' if pure else ''} | "
                    f"{'yes' if 'request_id' in fields else ''} |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(table())

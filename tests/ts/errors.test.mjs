// The typed errors of @d2delta/client without a server: every reason of
// the enum has its class, and the classes follow the status codes that
// docs/api.md's reason table gives (independent of the mapping's code).
import { test, describe } from "node:test";
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { ROOT, importBrowserEntry, importPackage, skipUnlessBuilt } from "./package.mjs";

/** docs/api.md "Errors and what to do about them": reason -> the codes it names. */
function documentedCodes() {
  const text = readFileSync(join(ROOT, "docs", "api.md"), "utf8");
  const codes = new Map();
  for (const [, reasons, code] of text.matchAll(/^\| (`[A-Z_]+`(?:, `[A-Z_]+`)*) \| ([A-Z_ /()a-z]+?) \|/gm)) {
    for (const [, r] of reasons.matchAll(/`([A-Z_]+)`/g)) codes.set(r, code.match(/[A-Z][A-Z_]+/g));
  }
  return codes;
}

/** client/python/d2delta/_errors.py, _BY_REASON: reason -> the Python client's class name. */
function pythonClassOfReason() {
  const text = readFileSync(join(ROOT, "client", "python", "d2delta", "_errors.py"), "utf8");
  const table = /^_BY_REASON[^{]*\{([^}]*)\}/m.exec(text)?.[1] ?? "";
  return new Map([...table.matchAll(/"([A-Z_]+)":\s*(\w+)/g)].map(([, reason, name]) => [reason, name]));
}

/** The Python client's class names where TypeScript's differ (they follow the status codes). */
const TS_NAME_OF_PYTHON = {
  RequestError: "InvalidArgumentError", NameTakenError: "AlreadyExistsError",
  InterruptedCallError: "InterruptedError", CallCancelledError: "CancelledError",
  ConnectionLostError: "ConnectionError", ResourceError: "ResourceExhaustedError",
  InternalError: "ServerInternalError",
};

describe("typed errors", { skip: skipUnlessBuilt(["package"]) }, () => {
  let d2, connect;
  /** A ConnectError as a transport decodes the server's: an ErrorInfo detail. */
  const errorOf = (code, reason, metadata) => {
    const detail = { desc: d2.ErrorInfoSchema, value: { reason, domain: "d2delta.v1", metadata } };
    return new connect.ConnectError("refused", code, undefined, [detail]);
  };

  test("every ErrorReason maps to its own subclass, carrying reason, field, value, limit", async () => {
    d2 = await importPackage();
    connect = await import("@connectrpc/connect");
    const names = Object.keys(d2.ErrorReason).filter((k) => Number.isNaN(Number(k)) && k !== "UNSPECIFIED");
    assert.ok(names.length >= 45, `${names.length} reasons`);
    for (const name of names) {
      const Class = d2.errorClassOfReason[d2.ErrorReason[name]];
      assert.ok(Class, `no class for ${name}`);
      assert.ok(Class.prototype instanceof d2.D2DeltaError, `${name}: ${Class.name} is no D2DeltaError subclass`);
      const e = d2.toD2DeltaError(errorOf(connect.Code.FailedPrecondition, name,
        { field: "move.target.x_mm", value: "1.5", limit: "2", holder: "h" }));
      assert.ok(e instanceof Class && e instanceof Error, `${name} -> ${e.constructor.name}`);
      assert.equal(e.reason, d2.ErrorReason[name]);
      assert.equal(e.reasonName, name);
      assert.deepEqual([e.field, e.value, e.limit, e.metadata.holder], ["move.target.x_mm", "1.5", "2", "h"]);
      assert.equal(e.message, `FAILED_PRECONDITION: refused (reason ${name}; field=move.target.x_mm, value=1.5, limit=2, holder=h)`);
      assert.equal(d2.describeError(e).reasonName, name, "describeError of a typed error keeps its facts");
    }
  });

  test("the classes follow the documented status codes", () => {
    const byCode = {
      OUT_OF_RANGE: d2.OutOfRangeError, INVALID_ARGUMENT: d2.InvalidArgumentError,
      NOT_FOUND: d2.NotFoundError, ALREADY_EXISTS: d2.AlreadyExistsError,
      UNAUTHENTICATED: d2.AuthenticationError, PERMISSION_DENIED: d2.PermissionDeniedError,
      RESOURCE_EXHAUSTED: d2.ResourceExhaustedError, INTERNAL: d2.ServerInternalError,
      CANCELLED: d2.CancelledError,
    };
    const documented = documentedCodes();
    assert.ok(documented.size >= 40, `${documented.size} reasons in docs/api.md`);
    let checked = 0;
    for (const [reason, codes] of documented) {
      assert.ok(reason in d2.ErrorReason, `docs/api.md names ${reason}, not in the enum`);
      const Class = d2.errorClassOfReason[d2.ErrorReason[reason]];
      if (codes.length === 1 && byCode[codes[0]]) {
        assert.ok(Class === byCode[codes[0]] || Class.prototype instanceof byCode[codes[0]],
          `${reason} (${codes[0]}) is a ${Class.name}`);
        checked++;
      }
    }
    assert.ok(checked >= 15, `${checked} checked`);
    for (const r of ["LEASE_REQUIRED", "LEASE_HELD", "LEASE_EXPIRED", "LEASE_TAKEN"]) {
      assert.ok(d2.errorClassOfReason[d2.ErrorReason[r]] === d2.LeaseError ||
        d2.errorClassOfReason[d2.ErrorReason[r]].prototype instanceof d2.LeaseError, r);
    }
    assert.ok(d2.errorClassOfReason[d2.ErrorReason.BEYOND_REACH].prototype instanceof d2.OutOfRangeError);
    assert.equal(d2.errorClassOfReason[d2.ErrorReason.NOT_ENABLED], d2.NotEnabledError);
  });

  test("every reason maps to the class the Python client raises for it", () => {
    const python = pythonClassOfReason();
    assert.ok(python.size >= 45, `${python.size} reasons parsed from _errors.py`);
    const names = Object.keys(d2.ErrorReason).filter((k) => Number.isNaN(Number(k)) && k !== "UNSPECIFIED");
    for (const name of names) {
      const pythonName = python.get(name);
      assert.ok(pythonName, `_errors.py maps no ${name}`);
      const expected = d2[TS_NAME_OF_PYTHON[pythonName] ?? pythonName];
      assert.ok(expected, `no TypeScript class for Python's ${pythonName}`);
      assert.equal(d2.errorClassOfReason[d2.ErrorReason[name]], expected,
        `${name}: Python raises ${pythonName}, TypeScript ${d2.errorClassOfReason[d2.ErrorReason[name]].name}`);
    }
    assert.equal(d2.errorClassOfReason[d2.ErrorReason.REQUEST_IN_PROGRESS], d2.InterruptedError);
    assert.equal(d2.errorClassOfReason[d2.ErrorReason.CALIBRATION_NOT_APPLICABLE], d2.CalibrationError);
  });

  test("errors without a reason: by code, and a refused connection", async () => {
    assert.ok(d2.toD2DeltaError(new connect.ConnectError("x", connect.Code.ResourceExhausted)) instanceof d2.ResourceExhaustedError);
    assert.ok(d2.toD2DeltaError(new connect.ConnectError("x", connect.Code.DeadlineExceeded)) instanceof d2.DeadlineError);
    assert.ok(d2.toD2DeltaError(new connect.ConnectError("x", connect.Code.Unavailable)) instanceof d2.ConnectionError);
    assert.equal(d2.toD2DeltaError(new connect.ConnectError("x", connect.Code.DataLoss)).constructor, d2.D2DeltaError);
    // Nothing listens on port 1: fetch fails (UNKNOWN for connect-web), Node's http and http2 get ECONNREFUSED.
    const browser = await importBrowserEntry();
    for (const transport of [browser.createTransport({ baseUrl: "http://127.0.0.1:1" }),
      d2.createTransport({ baseUrl: "http://127.0.0.1:1" }),
      d2.createTransport({ protocol: "grpc", target: "127.0.0.1:1" })]) {
      await assert.rejects(new d2.Robot(transport).fk(0, 0), d2.ConnectionError);
    }
  });
});

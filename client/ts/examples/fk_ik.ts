// TypeScript (Node) example of @d2delta/client: d2deltad's forward and
// inverse kinematics, and a typed error, over gRPC or Connect.
//
//   node fk_ik.js [grpc|connect]        (default grpc)
//
// As d2ctl: D2DELTA_TARGET (gRPC, default 127.0.0.1:50051), D2DELTA_HTTP_URL
// (Connect, default http://127.0.0.1:8080), D2DELTA_TOKEN (a bearer token),
// D2DELTA_TLS_CA / D2DELTA_TLS_CERT / D2DELTA_TLS_KEY /
// D2DELTA_TLS_SERVER_NAME (gRPC over TLS; docs/security.md).
//
// Prints the results and exits 1 if they differ from paper-notes' reference
// values, so that the tests can run it as a check.
import { BeyondReachError, Robot, createTransport, type Protocol } from "@d2delta/client/node";

const protocol = (process.argv[2] ?? "grpc") as Protocol;
const robot = new Robot(createTransport({ protocol }));

const near = (a: number, b: number, tol: number) => Math.abs(a - b) <= tol;

const fk = await robot.fk(0.2, -0.1);
const o = fk.configuration?.tool ?? { xMm: NaN, yMm: NaN };
console.log(`FK(0.2, -0.1) = (${o.xMm.toFixed(9)}, ${o.yMm.toFixed(9)}) mm`);

const ik = await robot.ik(10, -150);
const q = ik.solutions[0]?.joints ?? { theta1Rad: NaN, theta4Rad: NaN };
console.log(`IK(10, -150) = (${q.theta1Rad.toFixed(12)}, ${q.theta4Rad.toFixed(12)}) rad`);

let refused = false;
try {
  await robot.ik(0, -300);
  console.error("IK(0, -300) should have been refused");
} catch (error) {
  if (!(error instanceof BeyondReachError)) throw error;
  console.log(`IK(0, -300): ${error.message}`);
  refused = true;
}

// paper-notes: FK(0.2, -0.1) = (-4.801082059, -124.382498598) mm;
// IK(10, -150), elbows out = (-0.367604772570, 0.202245426175) rad.
const ok = near(o.xMm, -4.801082059, 5e-10) && near(o.yMm, -124.382498598, 5e-10) &&
  near(q.theta1Rad, -0.367604772570, 5e-13) && near(q.theta4Rad, 0.202245426175, 5e-13);
if (!ok || !refused) {
  console.error("results differ from the reference values");
  process.exit(1);
}
console.log(`TypeScript example (${protocol}): all results match paper-notes`);

#!/usr/bin/env node
// JavaScript (Node) example: calls d2deltad's FK and IK with @grpc/grpc-js,
// loading the same .proto files as every other client.
//
//   node client/js/example.js [HOST:PORT]
//
// Security (docs/security.md), as for d2ctl: D2DELTA_TOKEN sends a bearer
// token with every call; D2DELTA_TLS_CA (a PEM CA bundle) turns TLS on, with
// D2DELTA_TLS_CERT / D2DELTA_TLS_KEY for a client certificate (mutual TLS)
// and D2DELTA_TLS_SERVER_NAME for the name checked in the server's.
//
// Prints the results and exits 1 if they differ from paper-notes' reference
// values (so the test command can run it as a check).

const fs = require('fs');
const path = require('path');
const grpc = require('@grpc/grpc-js');
const protoLoader = require('@grpc/proto-loader');

const target = process.argv[2] || process.env.D2DELTA_TARGET || '127.0.0.1:50051';
const protoDir = path.join(__dirname, '..', '..', 'proto');
// google/protobuf/descriptor.proto (the access option) from protoc's copy.
const includeDirs = [protoDir, '/usr/include'].filter((d) => fs.existsSync(d));
const definition = protoLoader.loadSync(
  path.join(protoDir, 'd2delta/v1/kinematics_service.proto'),
  { includeDirs, keepCase: true, longs: Number, enums: String, defaults: true });
const d2delta = grpc.loadPackageDefinition(definition).d2delta.v1;

function credentials() {
  const env = process.env;
  const file = (name) => (env[name] ? fs.readFileSync(env[name]) : null);
  if (!env.D2DELTA_TLS_CA && !env.D2DELTA_TLS_CERT) return grpc.credentials.createInsecure();
  return grpc.credentials.createSsl(file('D2DELTA_TLS_CA'), file('D2DELTA_TLS_KEY'),
    file('D2DELTA_TLS_CERT'));
}
const channelOptions = process.env.D2DELTA_TLS_SERVER_NAME
  ? { 'grpc.ssl_target_name_override': process.env.D2DELTA_TLS_SERVER_NAME } : {};
const client = new d2delta.KinematicsService(target, credentials(), channelOptions);
const metadata = new grpc.Metadata();
if (process.env.D2DELTA_TOKEN) metadata.add('authorization', `Bearer ${process.env.D2DELTA_TOKEN}`);

function call(method, request) {
  return new Promise((resolve, reject) => {
    const deadline = new Date(Date.now() + 5000);
    client[method](request, metadata, { deadline }, (err, response) =>
      err ? reject(err) : resolve(response));
  });
}

function near(a, b, tol) { return Math.abs(a - b) <= tol; }

async function main() {
  const fk = await call('ForwardKinematics', { joints: { theta1_rad: 0.2, theta4_rad: -0.1 } });
  const o = fk.configuration.tool;
  console.log(`FK(0.2, -0.1) = (${o.x_mm.toFixed(9)}, ${o.y_mm.toFixed(9)}) mm`);
  const ik = await call('InverseKinematics', { tool: { x_mm: 10, y_mm: -150 } });
  const q = ik.solutions[0].joints;
  console.log(`IK(10, -150) = (${q.theta1_rad.toFixed(12)}, ${q.theta4_rad.toFixed(12)}) rad`);
  let failed = false;
  try {
    await call('InverseKinematics', { tool: { x_mm: 0, y_mm: -300 } });
    failed = true;
    console.error('IK(0, -300) should have failed');
  } catch (err) {
    console.log(`IK(0, -300): ${grpc.status[err.code]}: ${err.details}`);
    failed = failed || err.code !== grpc.status.OUT_OF_RANGE;
  }
  const ok = near(o.x_mm, -4.801082059, 5e-10) && near(o.y_mm, -124.382498598, 5e-10) &&
    near(q.theta1_rad, -0.367604772570, 5e-13) && near(q.theta4_rad, 0.202245426175, 5e-13);
  if (!ok || failed) {
    console.error('results differ from the reference values');
    process.exit(1);
  }
  console.log('JS example: all results match paper-notes');
  client.close();
}

main().catch((err) => { console.error(err.message || err); process.exit(1); });

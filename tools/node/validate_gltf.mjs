// Validate a .glb/.gltf with the Khronos glTF validator; prints the report's issues as JSON.
import { readFileSync } from "node:fs";
import validator from "gltf-validator";

const path = process.argv[2];
const data = new Uint8Array(readFileSync(path));
const report = await validator.validateBytes(data, { maxIssues: 200 });
console.log(JSON.stringify({ uri: path, issues: report.issues, info: report.info }));

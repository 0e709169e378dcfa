// What Foxglove's rosbridge connection (RosbridgePlayer) does on connecting, done with the libraries it uses:
// roslib for the connection and the rosapi calls, @foxglove/rosmsg to parse the definitions,
// @foxglove/rosmsg-serialization (ROS 1) or @foxglove/rosmsg2-serialization (ROS 2) to read cbor-raw bytes.
// Usage: node foxglove_client.mjs ws://127.0.0.1:PORT
//
// 1. /rosapi/topics_and_raw_types: every typedef parsed; ROS 2 if rcl_interfaces/msg/Log is among the types,
//    ROS 1 if rosgraph_msgs/Log is, else "unknown" (Foxglove then assumes ROS 1 and warns);
// 2. /rosapi/nodes and /rosapi/node_details of each node;
// 3. /scan, /odom and /rosout subscribed three ways on three connections: cbor-raw (bytes read by the
//    message reader), cbor, and plain JSON; once two scans with one stamp arrived on all three, one JSON line.
import { Ros, Topic } from 'roslib';
import { parse } from '@foxglove/rosmsg';
import { MessageReader as Ros1Reader } from '@foxglove/rosmsg-serialization';
import { MessageReader as Ros2Reader } from '@foxglove/rosmsg2-serialization';

const url = process.argv[2];
const fail = (why) => { console.error(why); process.exit(2); };
let progress = {};
setTimeout(() => fail(`timed out; seen ${JSON.stringify(progress)}`), 15000).unref();

const connect = () => new Promise((resolve, reject) => {
  const ros = new Ros({ url });
  ros.on('connection', () => resolve(ros));
  ros.on('error', (error) => reject(new Error(`connection error: ${error}`)));
});
const call = (fn) => new Promise((resolve, reject) => fn(resolve, (error) => reject(new Error(String(error)))));

// typed arrays (a reader's Float32Array, a CBOR typed-array tag) as plain arrays, so JSON.stringify keeps them
const plain = (value) => {
  if (ArrayBuffer.isView(value) && !(value instanceof DataView)) return Array.from(value);
  if (Array.isArray(value)) return value.map(plain);
  if (value && typeof value === 'object') return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  if (typeof value === 'bigint') return Number(value);
  return value;
};
const stampKey = (stamp) => `${stamp.sec ?? stamp.secs}.${stamp.nsec ?? stamp.nanosec ?? stamp.nsecs}`;

const main = async () => {
  const ros = await connect();
  const raw = await call((ok, err) => ros.getTopicsAndRawTypes(ok, err));
  const rosVersion = raw.types.includes('rcl_interfaces/msg/Log') ? 2 : raw.types.includes('rosgraph_msgs/Log') ? 1 : 'unknown';
  const readers = {};
  const fieldsOf = {};
  raw.topics.forEach((topic, i) => {
    const definitions = parse(raw.typedefs_full_text[i], { ros2: rosVersion === 2 });
    readers[topic] = rosVersion === 2 ? new Ros2Reader(definitions) : new Ros1Reader(definitions);
    fieldsOf[topic] = definitions[0].definitions.filter((d) => !d.isConstant).map((d) => `${d.type}${d.isArray ? '[]' : ''} ${d.name}`);
  });

  const nodeNames = await call((ok, err) => ros.getNodes(ok, err));
  const nodes = {};
  for (const node of nodeNames) nodes[node] = await call((ok, err) => ros.getNodeDetails(node, ok, err));
  let unknownNode = null;
  try { await call((ok, err) => ros.getNodeDetails('/no_such_node', ok, err)); } catch (error) { unknownNode = error.message; }

  const ways = { raw: await connect(), cbor: await connect(), json: ros };
  const compression = { raw: 'cbor-raw', cbor: 'cbor', json: 'none' };
  const seen = { scan: { raw: {}, cbor: {}, json: {} }, odom: { raw: {}, cbor: {}, json: {} }, rosout: [], rawReceipt: null };
  const done = new Promise((resolve) => {
    const check = () => {
      progress = Object.fromEntries(Object.entries(seen).map(([k, v]) => [k, Array.isArray(v) ? v.length : v && typeof v === 'object' ? Object.fromEntries(Object.entries(v).map(([w, t]) => [w, Object.keys(t ?? {}).length])) : v]));
      const both = Object.keys(seen.scan.raw).filter((k) => k in seen.scan.cbor && k in seen.scan.json);
      const odom = Object.keys(seen.odom.raw).filter((k) => k in seen.odom.cbor && k in seen.odom.json);
      if (both.length >= 2 && odom.length >= 2) resolve({ both, odom });
    };
    for (const [way, connection] of Object.entries(ways)) {
      for (const name of ['scan', 'odom']) {
        const topic = new Topic({ ros: connection, name: `/${name}`, compression: compression[way] });
        topic.subscribe((message) => {
          let body = message;
          if (way === 'raw') {
            seen.rawReceipt = { keys: Object.keys(message).sort(), secs: message.secs, nsecs: message.nsecs };
            body = readers[`/${name}`].readMessage(new Uint8Array(message.bytes));
          }
          seen[name][way][stampKey(body.header.stamp)] = plain(body);
          check();
        });
      }
    }
    // /rosout read from its cbor-raw bytes too: the line rosbridge's node logs when a client connects
    new Topic({ ros: ways.raw, name: '/rosout', compression: 'cbor-raw' }).subscribe((message) => {
      seen.rosout.push(plain(readers['/rosout'].readMessage(new Uint8Array(message.bytes))));
    });
  });
  const { both, odom } = await done;
  // a late connection: rosbridge's node says so on /rosout
  const late = await connect();
  while (seen.rosout.length === 0) await new Promise((resolve) => setTimeout(resolve, 20));
  const pick = (table, keys) => keys.slice(0, 2).map((k) => ({ raw: table.raw[k], cbor: table.cbor[k], json: table.json[k] }));
  console.log(JSON.stringify({
    rosVersion, topics: raw.topics, types: raw.types, fields: fieldsOf, nodes, unknownNode,
    scans: pick(seen.scan, both), odoms: pick(seen.odom, odom), rosout: seen.rosout, rawReceipt: seen.rawReceipt,
  }));
  for (const connection of [...Object.values(ways), late]) connection.close();
  setTimeout(() => process.exit(0), 100);
};
main().catch((error) => fail(error.stack ?? String(error)));

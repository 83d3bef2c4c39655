// SPDX-License-Identifier: Apache-2.0
// Connects to a Foxglove WebSocket server with the npm client @foxglove/ws-protocol, subscribes to
// the channels whose topics are given, decodes every message against the schema the server
// advertised (protobufjs with the advertised FileDescriptorSet; ajv with the advertised JSON
// schema) and prints one JSON report on stdout.
//
// usage: node client.mjs ws://127.0.0.1:PORT TOPIC[,TOPIC...] SECONDS (at most; it also reports when the server
// closes the connection)
import wsProtocol from "@foxglove/ws-protocol";
import AjvModule from "ajv";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor/index.js";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;
const Ajv = AjvModule.default ?? AjvModule;

const [url, topicList, seconds] = process.argv.slice(2);
const wanted = new Set(topicList.split(",")); // "ALL": every advertised channel
const report = { url, subprotocol: null, server: null, capabilities: [], advertised: {}, topics: {}, times: 0,
                 lastTime: null, errors: [] };
const decoders = new Map(); // subscription id -> { topic, decode }
const ajv = new Ajv({ strict: false });

function decoderFor(channel) {
  if (channel.encoding === "protobuf" && channel.schemaEncoding === "protobuf") {
    const set = descriptor.FileDescriptorSet.decode(Buffer.from(channel.schema, "base64"));
    const type = protobuf.Root.fromDescriptor(set).lookupType(channel.schemaName);
    return (bytes) => {
      const object = type.toObject(type.decode(bytes), { longs: Number, defaults: false });
      const problem = type.verify(object);
      if (problem) throw new Error(problem);
      return object;
    };
  }
  if (channel.encoding === "json" && channel.schemaEncoding === "jsonschema") {
    const validate = ajv.compile(JSON.parse(channel.schema));
    return (bytes) => {
      const object = JSON.parse(new TextDecoder().decode(bytes));
      if (!validate(object)) throw new Error(ajv.errorsText(validate.errors));
      return object;
    };
  }
  throw new Error(`unexpected encoding ${channel.encoding} / ${channel.schemaEncoding}`);
}

function summarise(topic, object) {
  const t = report.topics[topic];
  if (object.transforms) for (const tf of object.transforms) t.frames[tf.child_frame_id ?? tf.childFrameId] = true;
  if (object.entities) for (const e of object.entities) t.entities[e.id] = true;
  if (object.message !== undefined && typeof object.message === "string") t.samples.push(object.message);
  if (t.samples.length > 5) t.samples.length = 5;
}

const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL, "foxglove.sdk.v1"]);
const client = new FoxgloveClient({ ws });
ws.on("open", () => { report.subprotocol = ws.protocol; });
client.on("error", (e) => report.errors.push(`client: ${e?.message ?? e}`));
client.on("serverInfo", (info) => { report.server = info.name; report.capabilities = info.capabilities; });
client.on("time", (event) => { report.times += 1; report.lastTime = Number(event.timestamp); });
client.on("advertise", (channels) => {
  for (const channel of channels) {
    report.advertised[channel.topic] = { schemaName: channel.schemaName, encoding: channel.encoding };
    if (!wanted.has("ALL") && !wanted.has(channel.topic)) continue;
    try {
      const decode = decoderFor(channel);
      report.topics[channel.topic] = { schemaName: channel.schemaName, encoding: channel.encoding, received: 0,
                                       decoded: 0, failures: [], frames: {}, entities: {}, samples: [] };
      decoders.set(client.subscribe(channel.id), { topic: channel.topic, decode });
    } catch (e) {
      report.errors.push(`${channel.topic}: ${e.message}`);
    }
  }
});
client.on("message", ({ subscriptionId, data }) => {
  const d = decoders.get(subscriptionId);
  if (!d) return;
  const t = report.topics[d.topic];
  t.received += 1;
  try {
    summarise(d.topic, d.decode(new Uint8Array(data.buffer, data.byteOffset, data.byteLength)));
    t.decoded += 1;
  } catch (e) {
    if (t.failures.length < 5) t.failures.push(e.message);
  }
});
ws.on("error", (e) => report.errors.push(`socket: ${e.message}`));

let reported = false;
function finish() {
  if (reported) return;
  reported = true;
  for (const t of Object.values(report.topics)) {
    t.frames = Object.keys(t.frames).sort();
    t.entities = Object.keys(t.entities).sort();
  }
  process.stdout.write(JSON.stringify(report) + "\n");
  client.close();
  process.exit(0);
}
// Report after SECONDS, or as soon as the server closes the connection (a live run that ended).
ws.on("close", () => { report.closedByServer = !reported; finish(); });
setTimeout(finish, Number(seconds) * 1000);

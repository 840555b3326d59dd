// MCAP interop with the reference TypeScript implementation (@mcap/core from npm), driven by interop_test.sh.
//
//   node interop.mjs read FILE EXPECTED_MESSAGES   read FILE with McapStreamReader and McapIndexedReader;
//                                                  both must see EXPECTED_MESSAGES messages, the same ones
//   node interop.mjs copy IN OUT                   rewrite IN (read by McapIndexedReader) with @mcap/core's McapWriter
//
// Exits non-zero with a one-line message on any disagreement.
import { readFile, writeFile } from "node:fs/promises";
import { createRequire } from "node:module";
import { McapIndexedReader, McapStreamReader, McapWriter, TempBuffer } from "@mcap/core";
import { decompress as zstdDecompress } from "fzstd";

const require = createRequire(import.meta.url);
const lz4 = require("lz4js");

const decompressHandlers = {
  zstd: (data, size) => {
    const out = zstdDecompress(data, new Uint8Array(Number(size)));
    return out;
  },
  lz4: (data, size) => Uint8Array.from(lz4.decompress(data, Number(size))),
};

function fail(message) {
  console.error(`interop.mjs: ${message}`);
  process.exit(1);
}

function bufferReadable(bytes) {
  return {
    size: async () => BigInt(bytes.byteLength),
    read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
  };
}

async function readStream(bytes) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(bytes);
  const messages = [];
  const channels = new Map();
  const schemas = new Map();
  for (let record; (record = reader.nextRecord()); ) {
    if (record.type === "Message") messages.push(record);
    else if (record.type === "Channel") channels.set(record.id, record);
    else if (record.type === "Schema") schemas.set(record.id, record);
  }
  if (!reader.done()) fail("McapStreamReader: the file did not end with a footer and magic");
  return { messages, channels, schemas };
}

async function readIndexed(bytes) {
  const reader = await McapIndexedReader.Initialize({ readable: bufferReadable(bytes), decompressHandlers });
  const messages = [];
  for await (const message of reader.readMessages()) messages.push(message);
  return { reader, messages };
}

function sameMessage(a, b) {
  if (a.channelId !== b.channelId || a.sequence !== b.sequence || a.logTime !== b.logTime) return false;
  if (a.publishTime !== b.publishTime || a.data.byteLength !== b.data.byteLength) return false;
  return a.data.every((byte, i) => byte === b.data[i]);
}

async function read(path, expected, schemaName = "core.JointStateOutputRecord") {
  const bytes = new Uint8Array(await readFile(path));
  const stream = await readStream(bytes);
  const { reader, messages } = await readIndexed(bytes);
  if (stream.messages.length !== expected) fail(`McapStreamReader: ${stream.messages.length} messages, expected ${expected}`);
  if (messages.length !== expected) fail(`McapIndexedReader: ${messages.length} messages, expected ${expected}`);
  if (reader.statistics?.messageCount !== BigInt(expected)) fail("McapIndexedReader: statistics disagree");
  // The indexed reader returns log-time order; ours are written in log-time order, so the order must match.
  for (let i = 0; i < expected; i++) {
    if (!sameMessage(stream.messages[i], messages[i])) fail(`message ${i} differs between the two readers`);
  }
  for (const channel of reader.channelsById.values()) {
    const schema = reader.schemasById.get(channel.schemaId);
    if (channel.messageEncoding !== "flatbuffer") fail(`channel ${channel.topic}: encoding ${channel.messageEncoding}`);
    if (schema?.name !== schemaName || schema.encoding !== "flatbuffer") {
      fail(`channel ${channel.topic}: schema ${schema?.name} / ${schema?.encoding}`);
    }
    if (String.fromCharCode(...schema.data.subarray(4, 8)) !== "BFBS") fail("schema data is not a .bfbs");
  }
  const topics = [...reader.channelsById.values()].map((c) => c.topic).sort().join(",");
  console.log(`interop.mjs: ${path}: ${expected} messages, topics ${topics}, both readers agree`);
}

async function copy(input, output) {
  const bytes = new Uint8Array(await readFile(input));
  const { reader, messages } = await readIndexed(bytes);
  const buffer = new TempBuffer();
  const writer = new McapWriter({ writable: buffer, chunkSize: 16 * 1024 });
  await writer.start({ profile: "teleop", library: "@mcap/core interop test" });
  const schemaIds = new Map();
  for (const schema of reader.schemasById.values()) {
    schemaIds.set(schema.id, await writer.registerSchema({ name: schema.name, encoding: schema.encoding, data: schema.data }));
  }
  const channelIds = new Map();
  for (const channel of reader.channelsById.values()) {
    channelIds.set(channel.id, await writer.registerChannel({
      topic: channel.topic,
      schemaId: schemaIds.get(channel.schemaId),
      messageEncoding: channel.messageEncoding,
      metadata: channel.metadata,
    }));
  }
  for (const message of messages) {
    await writer.addMessage({ ...message, channelId: channelIds.get(message.channelId) });
  }
  await writer.end();
  await writeFile(output, buffer.get());
  console.log(`interop.mjs: wrote ${messages.length} messages to ${output} with @mcap/core's McapWriter`);
}

const [command, ...args] = process.argv.slice(2);
try {
  if (command === "read" && (args.length === 2 || args.length === 3)) await read(args[0], Number(args[1]), args[2]);
  else if (command === "copy" && args.length === 2) await copy(args[0], args[1]);
  else fail("usage: interop.mjs read FILE EXPECTED_MESSAGES [SCHEMA] | copy IN OUT");
} catch (error) {
  fail(error?.message ?? String(error));
}

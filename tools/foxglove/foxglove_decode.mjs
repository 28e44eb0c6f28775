// Decode every message of ROS 2 MCAP bags the way Foxglove does: schemas (ros2msg) parsed by
// @foxglove/rosmsg in ROS 2 mode, CDR payloads read by @foxglove/rosmsg2-serialization.
// Each bag is read twice: with McapIndexedReader (summary + chunk indexes, what Foxglove uses
// for a complete file) and with McapStreamReader (record by record, what it falls back to).
// A decode also has to consume the whole payload (see layoutError), so a schema that decodes
// "something" from bytes of another layout is caught too.
//
// usage: node foxglove_decode.mjs [--show] BAG_DIR_OR_MCAP...
// (`make check-foxglove BAG=<bag dir>` runs `npm ci` here first if node_modules is missing;
// package.json pins the library versions, package-lock.json the whole tree.)
// exit 0 when every message of every file decoded; 1 on any failure (printed).
import { open, readFile, readdir, stat } from 'node:fs/promises';
import path from 'node:path';
import { McapIndexedReader, McapStreamReader } from '@mcap/core';
import { FileHandleReadable } from '@mcap/nodejs';
import { loadDecompressHandlers } from '@mcap/support';
import { parse } from '@foxglove/rosmsg';
import { MessageReader, MessageWriter } from '@foxglove/rosmsg2-serialization';

const show = process.argv.includes('--show');
const inputs = process.argv.slice(2).filter((a) => a !== '--show');
if (inputs.length === 0) {
  console.error('usage: node foxglove_decode.mjs [--show] BAG_DIR_OR_MCAP...');
  process.exit(2);
}
const decompressHandlers = await loadDecompressHandlers();

async function mcapFiles(p) {
  if ((await stat(p)).isFile()) return [p];
  const names = (await readdir(p)).filter((n) => n.endsWith('.mcap')).sort();
  if (names.length === 0) throw new Error(`${p}: no .mcap file`);
  return names.map((n) => path.join(p, n));
}

function codecFor(schema, channel, codecs) {
  if (codecs.has(channel.id)) return codecs.get(channel.id);
  if (!schema) throw new Error(`channel ${channel.topic}: no schema`);
  if (schema.encoding !== 'ros2msg') {
    throw new Error(`channel ${channel.topic}: schema encoding ${schema.encoding}, not ros2msg`);
  }
  if (channel.messageEncoding !== 'cdr') {
    throw new Error(`channel ${channel.topic}: message encoding ${channel.messageEncoding}`);
  }
  const text = new TextDecoder().decode(schema.data);
  const defs = parse(text, { ros2: true });
  const codec = { reader: new MessageReader(defs), writer: new MessageWriter(defs),
                  name: schema.name };
  codecs.set(channel.id, codec);
  return codec;
}

// The decode has to use up the payload (CDR lets a reader stop early, so a schema that does
// not match the bytes can still "decode"): at most 3 bytes of final alignment padding may
// remain. Re-encoding the decoded object has to give a payload of the same length. (Padding
// bytes inside the payload are not compared: Fast CDR leaves them uninitialised.)
function layoutError(data, reader, writer, obj) {
  const used = reader.lastReadByteLength();
  if (data.length - used < 0 || data.length - used > 3) {
    return `decode used ${used} of ${data.length} bytes`;
  }
  const again = writer.calculateByteSize(obj);
  if (again !== used && again !== data.length) return `re-encoded size ${again} vs ${used}`;
  return null;
}

function decode(codec, channel, message, tally, errors) {
  const t = tally.get(channel.topic) ?? { type: codec.name, count: 0, first: undefined };
  tally.set(channel.topic, t);
  try {
    const obj = codec.reader.readMessage(message.data);
    const err = layoutError(message.data, codec.reader, codec.writer, obj);
    if (err) throw new Error(err);
    if (t.first === undefined) t.first = obj;
    t.count += 1;
  } catch (e) {
    errors.push(`${channel.topic} seq ${message.sequence} log_time ${message.logTime}: ${e.message}`);
  }
}

async function readIndexed(file) {
  const handle = await open(file, 'r');
  try {
    const reader = await McapIndexedReader.Initialize({
      readable: new FileHandleReadable(handle), decompressHandlers });
    const codecs = new Map();
    const tally = new Map();
    const errors = [];
    for await (const message of reader.readMessages()) {
      const channel = reader.channelsById.get(message.channelId);
      const codec = codecFor(reader.schemasById.get(channel.schemaId), channel, codecs);
      decode(codec, channel, message, tally, errors);
    }
    const stats = reader.statistics;
    if (stats) {
      for (const [id, n] of stats.channelMessageCounts) {
        const topic = reader.channelsById.get(id).topic;
        const got = tally.get(topic)?.count ?? 0;
        if (BigInt(got) !== n) errors.push(`${topic}: statistics say ${n}, decoded ${got}`);
      }
    }
    return { tally, errors, profile: reader.header.profile, library: reader.header.library,
             metadata: [...reader.metadataIndexes.map((m) => m.name)] };
  } finally {
    await handle.close();
  }
}

async function readStreamed(file) {
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(new Uint8Array(await readFile(file)));
  const schemas = new Map();
  const channels = new Map();
  const codecs = new Map();
  const tally = new Map();
  const errors = [];
  let record;
  let sawFooter = false;
  while ((record = stream.nextRecord())) {
    if (record.type === 'Schema') schemas.set(record.id, record);
    else if (record.type === 'Channel') channels.set(record.id, record);
    else if (record.type === 'Footer') sawFooter = true;
    else if (record.type === 'Message') {
      const channel = channels.get(record.channelId);
      const codec = codecFor(schemas.get(channel.schemaId), channel, codecs);
      decode(codec, channel, record, tally, errors);
    }
  }
  if (!sawFooter) errors.push('stream ended without a Footer record (file not finished)');
  return { tally, errors };
}

function counts(tally) {
  return [...tally.entries()].sort().map(([k, v]) => `${k}=${v.count}`).join(' ');
}

let failed = false;
for (const input of inputs) {
  for (const file of await mcapFiles(input)) {
    let indexed;
    let streamed;
    try {
      indexed = await readIndexed(file);
    } catch (e) {
      indexed = { tally: new Map(), errors: [`indexed reader: ${e.message}`] };
    }
    try {
      streamed = await readStreamed(file);
    } catch (e) {
      streamed = { tally: new Map(), errors: [`stream reader: ${e.message}`] };
    }
    if (counts(indexed.tally) !== counts(streamed.tally)) {
      indexed.errors.push(`indexed and streamed counts differ: ${counts(streamed.tally)}`);
    }
    const errors = [...indexed.errors, ...streamed.errors];
    console.log(`${file}: profile=${indexed.profile} library=${indexed.library} ` +
                `metadata=[${indexed.metadata ?? ''}]`);
    for (const [topic, t] of [...indexed.tally.entries()].sort()) {
      console.log(`  ${topic.padEnd(28)} ${t.type.padEnd(34)} ${t.count}`);
      if (show && t.first !== undefined) {
        console.log(`    first: ${JSON.stringify(t.first, (k, v) =>
          (typeof v === 'bigint' ? v.toString() : ArrayBuffer.isView(v) ? Array.from(v) : v))}`);
      }
    }
    for (const e of errors.slice(0, 20)) console.log(`  ERROR ${e}`);
    if (errors.length > 20) console.log(`  ... ${errors.length - 20} more errors`);
    console.log(errors.length ? `  FAIL (${errors.length} errors)` : '  OK');
    failed ||= errors.length > 0;
  }
}
process.exit(failed ? 1 : 0);

//! A small MCAP writer for run files (MCAP specification v0, <https://mcap.dev/spec>).
//!
//! A run file is small (one run, ~100 kB) and is written whole: magic, header, the chunks
//! (schemas, channels and messages, each chunk zstd-compressed in one call; a sweep's 4 s run
//! is one chunk, a long run one per [`CHUNK_BYTES`] of messages), metadata and
//! attachment records, data end, and a summary section (schemas, channels, statistics, the
//! chunk, attachment and metadata indexes, summary offsets), footer and magic. The file is
//! assembled in a reusable buffer and handed to the caller as one slice, or, for a long run,
//! streamed: [`McapWriter::spill`] moves the closed chunks to a writer as they are made (the
//! bytes are the same either way), so memory stays at about two chunks whatever the length.
//!
//! Why not `mcap::Writer` (which the reading side and the tests do use): it streams every
//! message through a CRC writer into a streaming zstd encoder, several small writes and an
//! allocation per message. For a run file of 2,000 small messages that plumbing cost more
//! than the compression itself (callgrind, 50-run sweep: 290 M instructions of stream calls,
//! copies and CRC updates against 217 M for zstd proper), and it wrote the summary's schema
//! and channel records in `HashMap` order, different in every process, so byte-reproducible
//! files had to go without a summary. Here the summary is complete and in id order, and the
//! record layout is checked against `mcap::Writer` byte for byte (tests below, uncompressed).
//!
//! Not written: message indexes (readers decompress a chunk whole; the index would be 16
//! bytes per message, uncompressed).

use std::borrow::BorrowMut;
use std::fmt;
use std::io::Write;

/// Chunk compression.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compression {
    /// zstd at this level (negative levels are zstd's fast modes).
    Zstd(i32),
    /// No compression (tests, debugging).
    None,
}

/// A writer error (only compression can fail; the output is memory).
#[derive(Debug)]
pub struct WriteError(String);

impl fmt::Display for WriteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "MCAP writer: {}", self.0)
    }
}

impl std::error::Error for WriteError {}

mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const ATTACHMENT: u8 = 0x09;
    pub const ATTACHMENT_INDEX: u8 = 0x0A;
    pub const STATISTICS: u8 = 0x0B;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
}

const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// Uncompressed size at which a chunk is closed (a 4 s run at 100 Hz, 216 kB, is one chunk;
/// long runs become several, so readers can stream them; `mcap::Writer` uses 768 KiB).
pub const CHUNK_BYTES: usize = 1 << 20;

/// Kept capacity of a [`Scratch`] buffer between files; a larger one (after a long run) is
/// released.
const KEEP_BYTES: usize = 4 << 20;

/// Most values [`McapWriter::message_f64s`] takes.
pub const MAX_F64S: usize = 32;

/// Buffers and the zstd context, reused from file to file (one per thread).
#[derive(Default)]
pub struct Scratch {
    out: Vec<u8>,
    chunk: Vec<u8>,
    packed: Vec<u8>,
    zstd: Option<(i32, zstd::bulk::Compressor<'static>)>,
}

/// Little-endian record encoding on a byte vector.
trait Put {
    fn u8(&mut self, v: u8);
    fn u16(&mut self, v: u16);
    fn u32(&mut self, v: u32);
    fn u64(&mut self, v: u64);
    fn string(&mut self, s: &str);
    /// Opens a record: opcode and a length placeholder; returns the position to close at.
    fn open(&mut self, opcode: u8) -> usize;
    /// Writes the record length for a record opened at `at`.
    fn close(&mut self, at: usize);
}

impl Put for Vec<u8> {
    fn u8(&mut self, v: u8) {
        self.push(v);
    }
    fn u16(&mut self, v: u16) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.u32(len32(s.len()));
        self.extend_from_slice(s.as_bytes());
    }
    fn open(&mut self, opcode: u8) -> usize {
        self.push(opcode);
        let at = self.len();
        self.u64(0);
        at
    }
    fn close(&mut self, at: usize) {
        let len = (self.len() - at - 8) as u64;
        self[at..at + 8].copy_from_slice(&len.to_le_bytes());
    }
}

fn len32(n: usize) -> u32 {
    u32::try_from(n).expect("an MCAP string or map longer than 4 GiB")
}

/// A `Map<string, string>`: byte length, then key/value strings.
fn put_str_map(b: &mut Vec<u8>, entries: &[(&str, &str)]) {
    let at = b.len();
    b.u32(0);
    for (k, v) in entries {
        b.string(k);
        b.string(v);
    }
    let n = len32(b.len() - at - 4);
    b[at..at + 4].copy_from_slice(&n.to_le_bytes());
}

struct SchemaRec {
    id: u16,
    name: String,
    encoding: String,
    data: Vec<u8>,
}

struct ChannelRec {
    id: u16,
    schema_id: u16,
    topic: String,
    encoding: String,
}

struct ChunkIndex {
    start_time: u64,
    end_time: u64,
    offset: u64,
    length: u64,
    compressed: u64,
    uncompressed: u64,
}

/// Where a record lies in the file (offset and length include opcode and length).
struct Span {
    offset: u64,
    length: u64,
}

struct MetadataIndex {
    at: Span,
    name: String,
}

struct AttachmentIndex {
    at: Span,
    log_time: u64,
    create_time: u64,
    data_size: u64,
    name: String,
    media_type: String,
}

/// One MCAP file being assembled in a [`Scratch`] (borrowed, or owned by a file that is
/// streamed, see [`McapWriter::spill`]).
pub struct McapWriter<S: BorrowMut<Scratch>> {
    s: S,
    /// Bytes already handed to a writer by [`McapWriter::spill`] (offsets count from the
    /// file's start).
    base: u64,
    /// CRC of those bytes (the data section's CRC covers them).
    spilled_crc: crc32fast::Hasher,
    compression: Compression,
    schemas: Vec<SchemaRec>,
    channels: Vec<ChannelRec>,
    /// Messages per channel (index: id - 1).
    counts: Vec<u64>,
    /// Sequence number of the last message.
    sequence: u32,
    /// Message time bounds of the whole file and of the open chunk.
    bounds: Option<(u64, u64)>,
    chunk_bounds: Option<(u64, u64)>,
    chunks: Vec<ChunkIndex>,
    attachments: Vec<AttachmentIndex>,
    metadata: Vec<MetadataIndex>,
}

impl<S: BorrowMut<Scratch>> McapWriter<S> {
    /// Starts a file: magic and header.
    pub fn new(mut s: S, profile: &str, library: &str, compression: Compression) -> Self {
        let b = s.borrow_mut();
        b.out.clear();
        b.chunk.clear();
        b.out.extend_from_slice(MAGIC);
        let at = b.out.open(op::HEADER);
        b.out.string(profile);
        b.out.string(library);
        b.out.close(at);
        McapWriter {
            s,
            base: 0,
            spilled_crc: crc32fast::Hasher::new(),
            compression,
            schemas: Vec::new(),
            channels: Vec::new(),
            counts: Vec::new(),
            sequence: 0,
            bounds: None,
            chunk_bounds: None,
            chunks: Vec::new(),
            attachments: Vec::new(),
            metadata: Vec::new(),
        }
    }

    /// Adds a schema (into the chunk); ids count from 1.
    pub fn add_schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> u16 {
        let id = u16::try_from(self.schemas.len() + 1).expect("fewer than 65535 schemas");
        let rec = SchemaRec {
            id,
            name: name.into(),
            encoding: encoding.into(),
            data: data.into(),
        };
        put_schema(&mut self.s.borrow_mut().chunk, &rec);
        self.schemas.push(rec);
        id
    }

    /// Adds a channel without metadata (into the chunk); ids count from 1.
    pub fn add_channel(&mut self, schema_id: u16, topic: &str, encoding: &str) -> u16 {
        let id = u16::try_from(self.channels.len() + 1).expect("fewer than 65535 channels");
        let rec = ChannelRec {
            id,
            schema_id,
            topic: topic.into(),
            encoding: encoding.into(),
        };
        put_channel(&mut self.s.borrow_mut().chunk, &rec);
        self.channels.push(rec);
        self.counts.push(0);
        id
    }

    /// Writes one message with payload `data` into the chunk. Messages are numbered 1, 2, ... in the order written (their `sequence`). A chunk that
    /// has grown past [`CHUNK_BYTES`] is closed after the message.
    ///
    /// # Errors
    /// Compression of a full chunk.
    pub fn message(&mut self, channel: u16, log_time: u64, publish_time: u64, data: &[u8]) -> Result<(), WriteError> {
        let sequence = self.next_sequence();
        let b = &mut self.s.borrow_mut().chunk;
        let at = b.open(op::MESSAGE);
        b.u16(channel);
        b.u32(sequence);
        b.u64(log_time);
        b.u64(publish_time);
        b.extend_from_slice(data);
        b.close(at);
        self.count(channel, log_time)
    }

    /// Writes one message whose payload is `prefix` followed by `values` as little-endian
    /// f64 (e.g. a CDR encapsulation header and float64 fields), in one copy.
    ///
    /// # Errors
    /// Compression of a full chunk.
    ///
    /// # Panics
    /// With more than [`MAX_F64S`] values or a prefix longer than 8 bytes.
    pub fn message_f64s(
        &mut self,
        channel: u16,
        log_time: u64,
        publish_time: u64,
        prefix: &[u8],
        values: &[f64],
    ) -> Result<(), WriteError> {
        let sequence = self.next_sequence();
        let mut buf = [0u8; 31 + 8 + 8 * MAX_F64S];
        let len = 22 + prefix.len() + 8 * values.len();
        buf[0] = op::MESSAGE;
        buf[1..9].copy_from_slice(&(len as u64).to_le_bytes());
        buf[9..11].copy_from_slice(&channel.to_le_bytes());
        buf[11..15].copy_from_slice(&sequence.to_le_bytes());
        buf[15..23].copy_from_slice(&log_time.to_le_bytes());
        buf[23..31].copy_from_slice(&publish_time.to_le_bytes());
        let body = &mut buf[31..9 + len];
        body[..prefix.len()].copy_from_slice(prefix);
        for (dst, v) in body[prefix.len()..].chunks_exact_mut(8).zip(values) {
            dst.copy_from_slice(&v.to_le_bytes());
        }
        self.s.borrow_mut().chunk.extend_from_slice(&buf[..9 + len]);
        self.count(channel, log_time)
    }

    fn next_sequence(&mut self) -> u32 {
        self.sequence += 1;
        self.sequence
    }

    /// Books a written message; closes the chunk when it is full.
    fn count(&mut self, channel: u16, log_time: u64) -> Result<(), WriteError> {
        self.counts[usize::from(channel) - 1] += 1;
        for bounds in [&mut self.bounds, &mut self.chunk_bounds] {
            *bounds = Some(bounds.map_or((log_time, log_time), |(a, z)| (a.min(log_time), z.max(log_time))));
        }
        if self.s.borrow().chunk.len() >= CHUNK_BYTES {
            self.finish_chunk()?;
        }
        Ok(())
    }

    /// Closes the open chunk (if it holds anything): compresses it and appends the record.
    fn finish_chunk(&mut self) -> Result<(), WriteError> {
        let s: &mut Scratch = self.s.borrow_mut();
        if s.chunk.is_empty() {
            return Ok(());
        }
        let crc = crc32fast::hash(&s.chunk);
        let (name, body): (&str, &[u8]) = match self.compression {
            Compression::None => ("", &s.chunk),
            Compression::Zstd(level) => {
                if s.zstd.as_ref().is_none_or(|(l, _)| *l != level) {
                    let c = zstd::bulk::Compressor::new(level).map_err(|e| WriteError(e.to_string()))?;
                    s.zstd = Some((level, c));
                }
                let (_, z) = s.zstd.as_mut().expect("just set");
                s.packed.clear();
                s.packed.reserve(zstd::zstd_safe::compress_bound(s.chunk.len()));
                z.compress_to_buffer(&s.chunk, &mut s.packed)
                    .map_err(|e| WriteError(e.to_string()))?;
                ("zstd", &s.packed)
            }
        };
        let (start_time, end_time) = self.chunk_bounds.take().unwrap_or((0, 0));
        let offset = s.out.len();
        let at = s.out.open(op::CHUNK);
        s.out.u64(start_time);
        s.out.u64(end_time);
        s.out.u64(s.chunk.len() as u64);
        s.out.u32(crc);
        s.out.string(name);
        s.out.u64(body.len() as u64);
        s.out.extend_from_slice(body);
        s.out.close(at);
        self.chunks.push(ChunkIndex {
            start_time,
            end_time,
            offset: self.base + offset as u64,
            length: (s.out.len() - offset) as u64,
            compressed: body.len() as u64,
            uncompressed: s.chunk.len() as u64,
        });
        s.chunk.clear();
        Ok(())
    }

    /// A metadata record (after the chunk).
    ///
    /// # Errors
    /// Compression of the open chunk.
    pub fn metadata(&mut self, name: &str, entries: &[(&str, &str)]) -> Result<(), WriteError> {
        self.finish_chunk()?;
        let out = &mut self.s.borrow_mut().out;
        let offset = out.len();
        let at = out.open(op::METADATA);
        out.string(name);
        put_str_map(out, entries);
        out.close(at);
        self.metadata.push(MetadataIndex {
            at: Span {
                offset: self.base + offset as u64,
                length: (out.len() - offset) as u64,
            },
            name: name.into(),
        });
        Ok(())
    }

    /// An attachment record (after the chunk), with its CRC.
    ///
    /// # Errors
    /// Compression of the open chunk.
    pub fn attachment(
        &mut self,
        log_time: u64,
        create_time: u64,
        name: &str,
        media_type: &str,
        data: &[u8],
    ) -> Result<(), WriteError> {
        self.finish_chunk()?;
        let out = &mut self.s.borrow_mut().out;
        let offset = out.len();
        let at = out.open(op::ATTACHMENT);
        out.u64(log_time);
        out.u64(create_time);
        out.string(name);
        out.string(media_type);
        out.u64(data.len() as u64);
        out.extend_from_slice(data);
        let crc = crc32fast::hash(&out[at + 8..]);
        out.u32(crc);
        out.close(at);
        self.attachments.push(AttachmentIndex {
            at: Span {
                offset: self.base + offset as u64,
                length: (out.len() - offset) as u64,
            },
            log_time,
            create_time,
            data_size: data.len() as u64,
            name: name.into(),
            media_type: media_type.into(),
        });
        Ok(())
    }

    /// Moves the bytes made so far (closed chunks, metadata, attachments) to `w` and forgets
    /// them: a long file is streamed with a call after each message (cheap while a chunk is
    /// open: there is nothing to move). The file's bytes do not depend on where it is called.
    ///
    /// # Errors
    /// `w`'s.
    pub fn spill(&mut self, w: &mut dyn Write) -> std::io::Result<()> {
        let out = &mut self.s.borrow_mut().out;
        if out.is_empty() {
            return Ok(());
        }
        w.write_all(out)?;
        self.spilled_crc.update(out);
        self.base += out.len() as u64;
        out.clear();
        Ok(())
    }

    /// Ends the data section and writes the summary and footer; returns the scratch, whose
    /// [`Scratch::bytes`] are the whole file (or, after [`McapWriter::spill`], the rest of it).
    ///
    /// # Errors
    /// Compression of the open chunk.
    pub fn finish(mut self) -> Result<S, WriteError> {
        self.finish_chunk()?;
        let base = self.base;
        let out = &mut self.s.borrow_mut().out;
        let mut crc = self.spilled_crc.clone();
        crc.update(out);
        let data_crc = crc.finalize();
        let at = out.open(op::DATA_END);
        out.u32(data_crc);
        out.close(at);

        let summary_start = out.len();
        let mut groups: Vec<(u8, usize, usize)> = Vec::new();
        let mut group = |out: &mut Vec<u8>, opcode: u8, write: &mut dyn FnMut(&mut Vec<u8>)| {
            let start = out.len();
            write(out);
            if out.len() > start {
                groups.push((opcode, start, out.len() - start));
            }
        };
        group(out, op::SCHEMA, &mut |o| {
            self.schemas.iter().for_each(|s| put_schema(o, s))
        });
        group(out, op::CHANNEL, &mut |o| {
            self.channels.iter().for_each(|c| put_channel(o, c))
        });
        group(out, op::STATISTICS, &mut |o| {
            let at = o.open(op::STATISTICS);
            o.u64(self.counts.iter().sum());
            o.u16(u16::try_from(self.schemas.len()).expect("checked at insertion"));
            o.u32(len32(self.channels.len()));
            o.u32(len32(self.attachments.len()));
            o.u32(len32(self.metadata.len()));
            o.u32(len32(self.chunks.len()));
            let (start, end) = self.bounds.unwrap_or((0, 0));
            o.u64(start);
            o.u64(end);
            let map_at = o.len();
            o.u32(0);
            // channels with messages (as mcap::Writer counts them)
            for (i, n) in self.counts.iter().enumerate().filter(|(_, n)| **n > 0) {
                o.u16(u16::try_from(i + 1).expect("checked at insertion"));
                o.u64(*n);
            }
            let n = len32(o.len() - map_at - 4);
            o[map_at..map_at + 4].copy_from_slice(&n.to_le_bytes());
            o.close(at);
        });
        let chunk_name = match self.compression {
            Compression::Zstd(_) => "zstd",
            Compression::None => "",
        };
        group(out, op::CHUNK_INDEX, &mut |o| {
            for c in &self.chunks {
                let at = o.open(op::CHUNK_INDEX);
                o.u64(c.start_time);
                o.u64(c.end_time);
                o.u64(c.offset);
                o.u64(c.length);
                o.u32(0); // message index offsets: none
                o.u64(0); // message index length
                o.string(chunk_name);
                o.u64(c.compressed);
                o.u64(c.uncompressed);
                o.close(at);
            }
        });
        group(out, op::ATTACHMENT_INDEX, &mut |o| {
            for a in &self.attachments {
                let at = o.open(op::ATTACHMENT_INDEX);
                o.u64(a.at.offset);
                o.u64(a.at.length);
                o.u64(a.log_time);
                o.u64(a.create_time);
                o.u64(a.data_size);
                o.string(&a.name);
                o.string(&a.media_type);
                o.close(at);
            }
        });
        group(out, op::METADATA_INDEX, &mut |o| {
            for m in &self.metadata {
                let at = o.open(op::METADATA_INDEX);
                o.u64(m.at.offset);
                o.u64(m.at.length);
                o.string(&m.name);
                o.close(at);
            }
        });
        let offsets_start = out.len();
        for (opcode, start, len) in &groups {
            let at = out.open(op::SUMMARY_OFFSET);
            out.u8(*opcode);
            out.u64(base + *start as u64);
            out.u64(*len as u64);
            out.close(at);
        }
        // the summary CRC covers the footer up to its own field, length included
        out.u8(op::FOOTER);
        out.u64(20);
        out.u64(base + summary_start as u64);
        out.u64(base + offsets_start as u64);
        let crc = crc32fast::hash(&out[summary_start..]);
        out.u32(crc);
        out.extend_from_slice(MAGIC);
        Ok(self.s)
    }
}

impl Scratch {
    /// The bytes of the last file [`McapWriter::finish`] ended that were not spilled.
    pub fn bytes(&self) -> &[u8] {
        &self.out
    }

    /// Releases buffers grown beyond a few MiB by a long run (called after the file is out).
    pub fn trim(&mut self) {
        for b in [&mut self.out, &mut self.chunk, &mut self.packed] {
            if b.capacity() > KEEP_BYTES {
                *b = Vec::new();
            }
        }
    }
}

fn put_schema(b: &mut Vec<u8>, s: &SchemaRec) {
    let at = b.open(op::SCHEMA);
    b.u16(s.id);
    b.string(&s.name);
    b.string(&s.encoding);
    b.u32(len32(s.data.len()));
    b.extend_from_slice(&s.data);
    b.close(at);
}

fn put_channel(b: &mut Vec<u8>, c: &ChannelRec) {
    let at = b.open(op::CHANNEL);
    b.u16(c.id);
    b.u16(c.schema_id);
    b.string(&c.topic);
    b.string(&c.encoding);
    put_str_map(b, &[]);
    b.close(at);
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;
    use std::io::Cursor;

    /// A file with every record kind, written by both writers.
    fn sample(compression: Compression) -> Vec<u8> {
        let mut s = Scratch::default();
        let mut w = McapWriter::new(&mut s, "ros2", "evdyn test", compression);
        let a = w.add_schema("pkg/msg/A", "ros2msg", b"float64 t\n");
        let b = w.add_schema("pkg/msg/B", "ros2msg", b"float64 x\nfloat64 y\n");
        let c1 = w.add_channel(a, "/a", "cdr");
        let c2 = w.add_channel(b, "/b", "cdr");
        for k in 0..50u32 {
            let t = u64::from(k) * 10_000_000;
            w.message(c1, t, t, &f64::from(k).to_le_bytes()).unwrap();
            w.message(c2, t, t + 1, &[k as u8; 16]).unwrap();
        }
        w.metadata("meta", &[("k1", "v1"), ("k2", "v2")]).unwrap();
        w.attachment(5, 6, "file.yaml", "application/yaml", b"a: 1\n").unwrap();
        w.finish().unwrap().bytes().to_vec()
    }

    fn sample_by_mcap_crate() -> Vec<u8> {
        let opts = mcap::WriteOptions::new()
            .compression(None)
            .profile("ros2")
            .library("evdyn test")
            .emit_message_indexes(false);
        let mut buf = Cursor::new(Vec::new());
        {
            let mut m = opts.create(&mut buf).unwrap();
            let a = m.add_schema("pkg/msg/A", "ros2msg", b"float64 t\n").unwrap();
            let b = m.add_schema("pkg/msg/B", "ros2msg", b"float64 x\nfloat64 y\n").unwrap();
            let c1 = m.add_channel(a, "/a", "cdr", &BTreeMap::new()).unwrap();
            let c2 = m.add_channel(b, "/b", "cdr", &BTreeMap::new()).unwrap();
            for k in 0..50u32 {
                let t = u64::from(k) * 10_000_000;
                let h = |channel_id, sequence, publish_time| mcap::records::MessageHeader {
                    channel_id,
                    sequence,
                    log_time: t,
                    publish_time,
                };
                m.write_to_known_channel(&h(c1, 2 * k + 1, t), &f64::from(k).to_le_bytes())
                    .unwrap();
                m.write_to_known_channel(&h(c2, 2 * k + 2, t + 1), &[k as u8; 16])
                    .unwrap();
            }
            let meta = [("k1", "v1"), ("k2", "v2")]
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect();
            m.write_metadata(&mcap::records::Metadata {
                name: "meta".into(),
                metadata: meta,
            })
            .unwrap();
            m.attach(&mcap::Attachment {
                log_time: 5,
                create_time: 6,
                name: "file.yaml".into(),
                media_type: "application/yaml".into(),
                data: std::borrow::Cow::Borrowed(b"a: 1\n"),
            })
            .unwrap();
            m.finish().unwrap();
        }
        buf.into_inner()
    }

    fn records(bytes: &[u8]) -> Vec<mcap::records::Record<'static>> {
        mcap::read::LinearReader::new(bytes)
            .unwrap()
            .map(|r| r.unwrap().into_owned())
            .collect()
    }

    #[test]
    fn data_section_matches_the_mcap_crate_byte_for_byte() {
        let ours = sample(Compression::None);
        let theirs = sample_by_mcap_crate();
        // everything up to and including the data end record (with its CRC) is identical
        let data_end = |b: &[u8]| {
            let recs = records(b);
            assert!(matches!(recs.last(), Some(mcap::records::Record::Footer(_))));
            mcap::read::footer(b).unwrap().summary_start as usize
        };
        let (a, b) = (data_end(&ours), data_end(&theirs));
        assert!(a > 0 && a == b, "summary starts at {a} and {b}");
        assert_eq!(ours[..a], theirs[..b]);
    }

    #[test]
    fn summary_matches_the_mcap_crate_up_to_record_order() {
        assert!(validated_records(&sample(Compression::None)) > 10);
        assert!(validated_records(&sample_by_mcap_crate()) > 10);
        let ours = mcap::Summary::read(&sample(Compression::None)).unwrap().unwrap();
        let theirs = mcap::Summary::read(&sample_by_mcap_crate()).unwrap().unwrap();
        assert_eq!(ours.stats, theirs.stats);
        assert_eq!(ours.attachment_indexes, theirs.attachment_indexes);
        assert_eq!(ours.metadata_indexes, theirs.metadata_indexes);
        assert_eq!(ours.chunk_indexes, theirs.chunk_indexes);
        assert_eq!(ours.schemas, theirs.schemas);
        assert_eq!(ours.channels, theirs.channels);
    }

    /// Reads every record with the chunk, data-section and summary CRCs checked (the
    /// attachment CRC is checked by the parser); returns the record count.
    pub(crate) fn validated_records(bytes: &[u8]) -> usize {
        use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
        let mut r = LinearReader::new_with_options(
            LinearReaderOptions::default()
                .with_validate_chunk_crcs(true)
                .with_validate_data_section_crc(true)
                .with_validate_summary_section_crc(true),
        );
        let (mut pos, mut n) = (0, 0);
        loop {
            let want = match r.next_event() {
                None => break,
                Some(Ok(LinearReadEvent::ReadRequest(want))) => want,
                Some(Ok(LinearReadEvent::Record { data, opcode })) => {
                    mcap::parse_record(opcode, data).unwrap();
                    n += 1;
                    continue;
                }
                Some(Err(e)) => panic!("invalid MCAP: {e}"),
            };
            let k = want.min(bytes.len() - pos);
            r.insert(k).copy_from_slice(&bytes[pos..pos + k]);
            r.notify_read(k);
            pos += k;
        }
        n
    }

    #[test]
    fn zstd_file_reads_back_with_every_crc_checked() {
        let bytes = sample(Compression::Zstd(-1));
        let plain = sample(Compression::None);
        let msgs = |b: &[u8]| -> Vec<(u16, u64, Vec<u8>)> {
            mcap::MessageStream::new(b)
                .unwrap()
                .map(|m| {
                    let m = m.unwrap();
                    (m.channel.id, m.log_time, m.data.into_owned())
                })
                .collect()
        };
        assert_eq!(msgs(&bytes).len(), 100);
        assert_eq!(msgs(&bytes), msgs(&plain));
        assert!(bytes.len() < plain.len());
        assert!(validated_records(&bytes) > 10);
        let s = mcap::Summary::read(&bytes).unwrap().unwrap();
        assert_eq!(s.chunk_indexes[0].compression, "zstd");
        assert_eq!(s.stats.as_ref().unwrap().message_count, 100);
        // indexed reading through the summary
        let via_index: Vec<_> = s
            .stream_chunk(&bytes, &s.chunk_indexes[0])
            .unwrap()
            .map(|m| m.unwrap().sequence)
            .collect();
        assert_eq!(via_index, (1..=100).collect::<Vec<u32>>());
    }

    #[test]
    fn f64_messages_equal_general_messages() {
        let vals = [1.5, -2.25, f64::NAN, 1e300];
        let file = |fast: bool| {
            let mut s = Scratch::default();
            let mut w = McapWriter::new(&mut s, "", "x", Compression::None);
            let a = w.add_schema("A", "ros2msg", b"float64 a\n");
            let c = w.add_channel(a, "/a", "cdr");
            for k in 0..3u32 {
                if fast {
                    w.message_f64s(c, 10 * u64::from(k), 5, &[0, 1, 0, 0], &vals).unwrap();
                } else {
                    let mut b = vec![0, 1, 0, 0];
                    vals.iter().for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
                    w.message(c, 10 * u64::from(k), 5, &b).unwrap();
                }
            }
            w.finish().unwrap().bytes().to_vec()
        };
        assert_eq!(file(true), file(false));
    }

    #[test]
    fn long_files_are_cut_into_chunks_and_read_back() {
        let mut s = Scratch::default();
        let mut w = McapWriter::new(&mut s, "", "x", Compression::Zstd(-5));
        let a = w.add_schema("A", "ros2msg", b"float64 a\n");
        let c = w.add_channel(a, "/a", "cdr");
        let n = 40_000u32; // ~2.5 MB of messages
        for k in 0..n {
            let v = [f64::from(k); 4];
            w.message_f64s(c, u64::from(k), u64::from(k), &[0, 1, 0, 0], &v)
                .unwrap();
        }
        let bytes = w.finish().unwrap().bytes().to_vec();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        assert_eq!(summary.chunk_indexes.len(), 3);
        assert!(summary
            .chunk_indexes
            .iter()
            .all(|i| i.uncompressed_size <= (CHUNK_BYTES + 64) as u64));
        let times: Vec<u64> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| m.unwrap().log_time)
            .collect();
        assert_eq!(times, (0..u64::from(n)).collect::<Vec<_>>());
        assert!(validated_records(&bytes) > 3);
        s.trim();
        assert!(s.out.capacity() <= KEEP_BYTES);
    }

    /// A streamed file (chunks spilled to a writer as they close, from an owned scratch) has
    /// the bytes of the same file assembled in memory, and holds about one chunk at a time.
    #[test]
    fn spilled_files_equal_files_made_in_memory() {
        // (file, most bytes held in the scratch)
        let file = |spill: bool| -> (Vec<u8>, usize) {
            let mut streamed = Vec::new();
            let mut w = McapWriter::new(Scratch::default(), "", "x", Compression::Zstd(-5));
            let a = w.add_schema("A", "ros2msg", b"float64 a\n");
            let c = w.add_channel(a, "/a", "cdr");
            let mut held = 0;
            for k in 0..40_000u32 {
                let v = [f64::from(k); 4];
                w.message_f64s(c, u64::from(k), u64::from(k), &[0, 1, 0, 0], &v)
                    .unwrap();
                if spill {
                    w.spill(&mut streamed).unwrap();
                }
                held = held.max(w.s.out.len() + w.s.chunk.len());
            }
            w.metadata("m", &[("k", "v")]).unwrap();
            streamed.extend_from_slice(w.finish().unwrap().bytes());
            (streamed, held)
        };
        let (whole, _) = file(false);
        let (streamed, held) = file(true);
        assert!(streamed == whole, "streamed bytes differ");
        assert!(held <= CHUNK_BYTES + 64, "{held} bytes held");
        assert!(validated_records(&streamed) > 3);
    }

    #[test]
    fn scratch_reuse_gives_identical_files() {
        let mut s = Scratch::default();
        let one = |s: &mut Scratch, n: u32| {
            let mut w = McapWriter::new(s, "", "x", Compression::Zstd(1));
            let a = w.add_schema("A", "jsonschema", b"{}");
            let c = w.add_channel(a, "/a", "json");
            for k in 0..n {
                w.message(c, u64::from(k), u64::from(k), b"{\"v\":1}").unwrap();
            }
            w.finish().unwrap().bytes().to_vec()
        };
        let first = one(&mut s, 30);
        let _other = one(&mut s, 7);
        assert_eq!(one(&mut s, 30), first);
        assert_eq!(one(&mut Scratch::default(), 30), first);
    }
}

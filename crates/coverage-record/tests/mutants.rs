//! Mutated recordings never crash the reader: thousands of seeded mutants
//! of a real recording (record and field lengths set to huge values,
//! summary offsets moved, ids and bytes flipped, the file cut short) are
//! each read back as a recording or refused with one line naming the file,
//! and none reaches the mcap crate in a state that makes it panic.

use std::path::{Path, PathBuf};

use coverage_density::{Density, DensityUpdate};
use coverage_record::check::MAGIC;
use coverage_record::{read, Recorder};
use coverage_wire::{CommandMsg, NetStats, ViewMsg, ViewRobot, WireCommand};

/// Mutants per kind of mutation (the test's bound: a few thousand reads of
/// a file of some kilobytes).
const MUTANTS_PER_KIND: usize = 1000;

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        // xorshift64*
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

fn frame(tick: u64) -> ViewMsg {
    let x = 0.01 * tick as f64;
    ViewMsg::new(
        tick,
        tick as f64 * 0.033,
        10,
        0,
        1.0 / (1.0 + tick as f64),
        0.01 * tick as f64,
        vec![
            ViewRobot::new(0, [x, 0.1, 0.2], [x, 0.1], [0.3, 0.3], 0, 0),
            ViewRobot::new(4, [-x, 0.2, -1.0], [-x, 0.2], [-0.3, 0.3], 0, 0),
        ],
        vec![
            vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]],
            vec![[0.0, 0.0], [-1.0, 0.0], [-1.0, 1.0]],
        ],
    )
}

fn original(dir: &Path) -> Vec<u8> {
    let path = dir.join("original.mcap");
    let density = Density::paper();
    let mut rec = Recorder::create(&path, "name = \"mutants\"\n", &density).unwrap();
    for k in 0..12 {
        let f = frame(k);
        rec.frame(&f).unwrap();
        let c = CommandMsg::new(
            4,
            k,
            WireCommand::Unicycle { v: 0.1, omega: 0.2 },
            [0.1, 0.0],
            [0.1, 0.0],
            0.0,
            0.5,
            0,
            true,
            0.3,
            10,
            vec![0],
            NetStats::default(),
            0,
        );
        rec.command(f.time, &c).unwrap();
        if k == 6 {
            let mut bumps = density.bumps.clone();
            bumps[0].center = [0.5, 0.5];
            let u = DensityUpdate {
                version: 1,
                start: f.time,
                duration: 0.5,
                bumps,
            };
            rec.density_update(f.time, density.base, &u).unwrap();
        }
    }
    rec.finish().unwrap();
    with_attachment_and_metadata(&std::fs::read(&path).unwrap())
}

/// The recording with an attachment and a metadata record after its
/// header, as another tool might add them (our recorder writes neither),
/// so that their length fields are mutated too.
fn with_attachment_and_metadata(bytes: &[u8]) -> Vec<u8> {
    fn string(out: &mut Vec<u8>, s: &str) {
        out.extend_from_slice(&(s.len() as u32).to_le_bytes());
        out.extend_from_slice(s.as_bytes());
    }
    fn record(out: &mut Vec<u8>, opcode: u8, body: &[u8]) {
        out.push(opcode);
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(body);
    }
    let mut attachment = Vec::new();
    attachment.extend_from_slice(&[0; 16]); // log and create times
    string(&mut attachment, "notes.txt");
    string(&mut attachment, "text/plain");
    attachment.extend_from_slice(&5u64.to_le_bytes());
    attachment.extend_from_slice(b"hello");
    attachment.extend_from_slice(&0u32.to_le_bytes()); // no crc
    let mut metadata = Vec::new();
    string(&mut metadata, "site");
    let mut map = Vec::new();
    string(&mut map, "lab");
    string(&mut map, "arena 2");
    metadata.extend_from_slice(&(map.len() as u32).to_le_bytes());
    metadata.extend_from_slice(&map);
    let header_len = u64::from_le_bytes(bytes[9..17].try_into().unwrap()) as usize;
    let split = MAGIC.len() + 9 + header_len;
    let mut out = bytes[..split].to_vec();
    record(&mut out, 0x09, &attachment);
    record(&mut out, 0x0C, &metadata);
    out.extend_from_slice(&bytes[split..]);
    out
}

/// Offsets of every record's length field, in the file and in its chunks
/// (found by walking the original, which is well framed).
fn length_fields(bytes: &[u8]) -> Vec<usize> {
    fn walk(bytes: &[u8], start: usize, end: usize, out: &mut Vec<usize>) {
        let mut at = start;
        while at + 9 <= end {
            let opcode = bytes[at];
            let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
            out.push(at + 1);
            let body = at + 9;
            if opcode == 0x06 {
                // chunk: 8 + 8 + 8 + 4, compression string, records length
                let c = body + 28;
                let clen = u32::from_le_bytes(bytes[c..c + 4].try_into().unwrap()) as usize;
                let r = c + 4 + clen;
                out.push(r); // the records' own length
                walk(bytes, r + 8, body + len, out);
            }
            at = body + len;
        }
    }
    let mut out = Vec::new();
    walk(bytes, MAGIC.len(), bytes.len() - MAGIC.len(), &mut out);
    out
}

const HUGE: [u64; 6] = [u64::MAX, 1 << 62, 1 << 32, (1 << 32) - 1, u64::MAX / 2, 0];

fn mutants(bytes: &[u8]) -> Vec<(String, Vec<u8>)> {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let fields = length_fields(bytes);
    assert!(fields.len() > 20, "the original has records to mutate");
    let mut out = Vec::new();
    // every record length, set to each huge value and off by one
    for &at in &fields {
        let was = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
        for v in HUGE.into_iter().chain([was + 1, was.saturating_sub(1)]) {
            let mut m = bytes.to_vec();
            m[at..at + 8].copy_from_slice(&v.to_le_bytes());
            out.push((format!("length at {at} = {v}"), m));
        }
    }
    // any 8 or 4 bytes set to a huge value (fields inside records: string,
    // map and data lengths, offsets of the summary and the footer)
    for _ in 0..MUTANTS_PER_KIND {
        let at = rng.below(bytes.len() - 8);
        let v = HUGE[rng.below(HUGE.len())];
        let mut m = bytes.to_vec();
        if rng.next() % 2 == 0 {
            m[at..at + 8].copy_from_slice(&v.to_le_bytes());
        } else {
            m[at..at + 4].copy_from_slice(&(v as u32).to_le_bytes());
        }
        out.push((format!("word at {at} = {v}"), m));
    }
    // bytes flipped (ids, digits, opcodes, JSON)
    for _ in 0..MUTANTS_PER_KIND {
        let mut m = bytes.to_vec();
        let mut what = String::from("bytes");
        for _ in 0..1 + rng.below(4) {
            let at = rng.below(m.len());
            m[at] = rng.next() as u8;
            what += &format!(" {at}");
        }
        out.push((what, m));
    }
    // the file cut short, or cut and closed with the magic again
    for _ in 0..MUTANTS_PER_KIND / 2 {
        let at = rng.below(bytes.len());
        let mut m = bytes[..at].to_vec();
        if rng.next() % 2 == 0 {
            m.extend_from_slice(MAGIC);
        }
        out.push((format!("cut at {at}"), m));
    }
    // a slice of the file repeated (records duplicated or misaligned)
    for _ in 0..MUTANTS_PER_KIND / 2 {
        let a = rng.below(bytes.len());
        let b = (a + 1 + rng.below(64)).min(bytes.len());
        let mut m = bytes[..b].to_vec();
        m.extend_from_slice(&bytes[a..]);
        out.push((format!("repeat {a}..{b}"), m));
    }
    out
}

#[test]
fn mutated_recordings_are_read_or_refused_in_one_line() {
    let dir: PathBuf =
        std::env::temp_dir().join(format!("coverage-mutants-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bytes = original(&dir);
    std::fs::write(dir.join("spliced.mcap"), &bytes).unwrap();
    read(&dir.join("spliced.mcap")).expect("the original reads back");
    let path = dir.join("mutant.mcap");
    let name = path.display().to_string();
    let all = mutants(&bytes);
    assert!(all.len() > 3000, "{} mutants", all.len());
    let mut refused = 0;
    for (what, m) in &all {
        std::fs::write(&path, m).unwrap();
        match read(&path) {
            Ok(_) => {}
            Err(e) => {
                refused += 1;
                let line = e.to_string();
                assert!(!line.contains('\n'), "{what}: more than one line: {line}");
                assert!(
                    line.starts_with(&name),
                    "{what}: does not name the file: {line}"
                );
                assert!(
                    !line.contains("MCAP reader failed"),
                    "{what}: reached the guard, so the mcap crate panicked: {line}"
                );
            }
        }
    }
    // Most mutants break the file; all of them were read without a crash.
    assert!(
        refused * 2 > all.len(),
        "{refused} of {} refused",
        all.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use coverage_wire::{decode, encode, Message};

/// Encodes and decodes messages, counting bytes in and out and rejected
/// payloads. Cheap to clone (shared counters).
#[derive(Debug, Clone, Default)]
pub struct Traffic {
    inner: Arc<Counters>,
}

#[derive(Debug, Default)]
struct Counters {
    bytes_in: AtomicU64,
    bytes_out: AtomicU64,
    rejected: AtomicU64,
    dropped: AtomicU64,
}

impl Traffic {
    /// Encodes `m`, counting the bytes as sent.
    pub fn encode(&self, m: &Message) -> Vec<u8> {
        let bytes = encode(m);
        self.inner
            .bytes_out
            .fetch_add(bytes.len() as u64, Ordering::Relaxed);
        bytes
    }

    /// Decodes a received payload; a rejected one is counted and `None`.
    pub fn decode(&self, bytes: &[u8]) -> Option<Message> {
        self.inner
            .bytes_in
            .fetch_add(bytes.len() as u64, Ordering::Relaxed);
        match decode(bytes) {
            Ok(m) => Some(m),
            Err(_) => {
                self.inner.rejected.fetch_add(1, Ordering::Relaxed);
                None
            }
        }
    }

    /// Decodes a zenoh sample's payload.
    pub fn decode_sample(&self, sample: &zenoh::sample::Sample) -> Option<Message> {
        self.decode(&sample.payload().to_bytes())
    }

    /// Counts a payload as rejected (for a valid message on the wrong key).
    pub fn reject(&self) {
        self.inner.rejected.fetch_add(1, Ordering::Relaxed);
    }

    /// Counts a message dropped because the loop's queue was full.
    pub fn drop_one(&self) {
        self.inner.dropped.fetch_add(1, Ordering::Relaxed);
    }

    /// Messages dropped because the loop's queue was full.
    pub fn dropped(&self) -> u64 {
        self.inner.dropped.load(Ordering::Relaxed)
    }

    /// Bytes received.
    pub fn bytes_in(&self) -> u64 {
        self.inner.bytes_in.load(Ordering::Relaxed)
    }

    /// Bytes sent.
    pub fn bytes_out(&self) -> u64 {
        self.inner.bytes_out.load(Ordering::Relaxed)
    }

    /// Payloads rejected.
    pub fn rejected(&self) -> u64 {
        self.inner.rejected.load(Ordering::Relaxed)
    }
}

/// Declares a subscriber on `key` whose samples are decoded with `traffic`
/// and handed to `take`; a message `take` does not want (it returns
/// `false`: a valid message of the wrong kind for this key) is counted as
/// rejected, like a payload that does not decode.
///
/// # Errors
/// Zenoh's, as text.
pub async fn subscribe(
    session: &zenoh::Session,
    key: String,
    traffic: &Traffic,
    take: impl Fn(Message) -> bool + Send + Sync + 'static,
) -> Result<zenoh::pubsub::Subscriber<()>, String> {
    let traffic = traffic.clone();
    session
        .declare_subscriber(key)
        .callback(move |s| {
            if let Some(m) = traffic.decode_sample(&s) {
                if !take(m) {
                    traffic.reject();
                }
            }
        })
        .await
        .map_err(|e| e.to_string())
}

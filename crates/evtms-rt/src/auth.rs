//! The pre-shared key of a link and the HMAC-SHA256 tag it puts on every datagram.
//!
//! The keyed HMAC state is computed once, when the key is made; tagging or verifying a
//! datagram copies that state on the stack and hashes the datagram: no allocation.

use hmac::{Hmac, Mac};
use sha2::Sha256;
use thiserror::Error;

/// Length of the HMAC-SHA256 tag appended to a keyed datagram \[bytes\].
pub const TAG_LEN: usize = 32;
/// Shortest accepted key \[bytes\] (128 bits).
pub const MIN_KEY_LEN: usize = 16;
/// Longest accepted key \[bytes\] (a key file is read whole; HMAC hashes longer keys anyway).
pub const MAX_KEY_LEN: usize = 1024;

type HmacSha256 = Hmac<Sha256>;

/// Why bytes cannot be a key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum KeyError {
    /// Fewer than [`MIN_KEY_LEN`] bytes.
    #[error(
        "{len} bytes is too short for a key: at least {MIN_KEY_LEN} bytes (e.g. `head -c 32 /dev/urandom > link.key`)"
    )]
    TooShort {
        /// the length given \[bytes\]
        len: usize,
    },
    /// More than [`MAX_KEY_LEN`] bytes.
    #[error("{len} bytes is too long for a key: at most {MAX_KEY_LEN} bytes")]
    TooLong {
        /// the length given \[bytes\]
        len: usize,
    },
}

/// A pre-shared link key with its keyed HMAC-SHA256 state. `Debug` never shows the key.
#[derive(Clone)]
pub struct Key {
    bytes: Vec<u8>,
    mac: HmacSha256,
}

impl Key {
    /// A key from its bytes ([`MIN_KEY_LEN`]…[`MAX_KEY_LEN`] of them).
    pub fn new(bytes: &[u8]) -> Result<Self, KeyError> {
        let len = bytes.len();
        if len < MIN_KEY_LEN {
            return Err(KeyError::TooShort { len });
        }
        if len > MAX_KEY_LEN {
            return Err(KeyError::TooLong { len });
        }
        let mac = HmacSha256::new_from_slice(bytes).map_err(|_| KeyError::TooShort { len })?;
        Ok(Self { bytes: bytes.to_vec(), mac })
    }

    /// The tag of `data`.
    #[inline]
    pub fn tag(&self, data: &[u8]) -> [u8; TAG_LEN] {
        let mut m = self.mac.clone();
        m.update(data);
        m.finalize().into_bytes().into()
    }

    /// Whether `tag` is the tag of `data` (compared in constant time).
    #[inline]
    pub fn verify(&self, data: &[u8], tag: &[u8]) -> bool {
        let mut m = self.mac.clone();
        m.update(data);
        m.verify_slice(tag).is_ok()
    }

    /// Length of the key \[bytes\].
    pub fn len(&self) -> usize {
        self.bytes.len()
    }

    /// Always false: a key has at least [`MIN_KEY_LEN`] bytes.
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }
}

impl PartialEq for Key {
    fn eq(&self, other: &Self) -> bool {
        self.bytes == other.bytes
    }
}

impl std::fmt::Debug for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Key({} bytes)", self.bytes.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_are_checked_and_the_key_is_not_printed() {
        assert_eq!(Key::new(&[1; 15]), Err(KeyError::TooShort { len: 15 }));
        assert_eq!(Key::new(&[1; MAX_KEY_LEN + 1]), Err(KeyError::TooLong { len: MAX_KEY_LEN + 1 }));
        let k = Key::new(b"0123456789abcdef").unwrap();
        assert_eq!(format!("{k:?}"), "Key(16 bytes)");
    }

    /// RFC 4231 test case 2 ("Jefe") is below our minimum key length; test case 1 with its
    /// 20-byte key 0x0b… and the data "Hi There".
    #[test]
    fn tag_is_hmac_sha256_of_rfc_4231() {
        let k = Key::new(&[0x0b; 20]).unwrap();
        let tag = k.tag(b"Hi There");
        let hex: String = tag.iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(hex, "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7");
        assert!(k.verify(b"Hi There", &tag));
        assert!(!k.verify(b"Hi there", &tag));
        assert!(!k.verify(b"Hi There", &tag[..31]));
    }
}

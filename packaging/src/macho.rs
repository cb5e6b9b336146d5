//! The Mach-O UUID made a function of the binary's content.
//!
//! zig's linker writes a different `LC_UUID` on every clean build of the same sources
//! (everything else in the dylib is byte-identical), which would make two builds of one
//! commit differ. Apple's linker derives the UUID from the content instead; this does the
//! same after linking: the UUID becomes the first 16 bytes of the SHA-256 of the file with
//! the UUID zeroed, marked as an RFC 9562 version-8 (custom) UUID. The dylib carries no code
//! signature (checked: a signed one is refused), so nothing else depends on those bytes.

use sha2::{Digest, Sha256};

const MH_MAGIC_64: u32 = 0xfeed_facf;
const LC_UUID: u32 = 0x1b;
const LC_CODE_SIGNATURE: u32 = 0x1d;
const HEADER_64: usize = 32;

fn u32_at(bytes: &[u8], offset: usize) -> Option<u32> {
    let b = bytes.get(offset..offset + 4)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Rewrites the `LC_UUID` of a little-endian 64-bit Mach-O image from its content.
pub fn set_content_uuid(bytes: &mut [u8]) -> Result<(), String> {
    if u32_at(bytes, 0) != Some(MH_MAGIC_64) {
        return Err("not a 64-bit little-endian Mach-O file".into());
    }
    let ncmds = u32_at(bytes, 16).ok_or("truncated Mach-O header")?;
    let mut offset = HEADER_64;
    let mut uuid_at = None;
    for _ in 0..ncmds {
        let cmd = u32_at(bytes, offset).ok_or("truncated Mach-O load command")?;
        let size = u32_at(bytes, offset + 4).ok_or("truncated Mach-O load command")?;
        match cmd {
            LC_UUID => uuid_at = Some(offset + 8),
            LC_CODE_SIGNATURE => {
                return Err("the Mach-O file is code-signed: its UUID cannot be rewritten".into())
            }
            _ => {}
        }
        if size < 8 {
            return Err(format!("Mach-O load command {cmd:#x} has size {size}"));
        }
        offset += size as usize;
    }
    let at = uuid_at.ok_or("the Mach-O file has no LC_UUID")?;
    let uuid = bytes
        .get_mut(at..at + 16)
        .ok_or("LC_UUID lies outside the file")?;
    uuid.fill(0);
    let digest = Sha256::digest(&*bytes);
    let mut new = [0u8; 16];
    new.copy_from_slice(&digest[..16]);
    new[6] = (new[6] & 0x0f) | 0x80;
    new[8] = (new[8] & 0x3f) | 0x80;
    bytes[at..at + 16].copy_from_slice(&new);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal Mach-O: the header, one LC_UUID holding `uuid`, and some content.
    fn image(uuid: u8, content: u8) -> Vec<u8> {
        let mut b = Vec::new();
        for word in [MH_MAGIC_64, 0x0100_0007, 3, 6, 1, 24, 0, 0] {
            b.extend(word.to_le_bytes());
        }
        b.extend(LC_UUID.to_le_bytes());
        b.extend(24u32.to_le_bytes());
        b.extend([uuid; 16]);
        b.extend([content; 64]);
        b
    }

    #[test]
    fn the_uuid_depends_on_the_content_only() {
        let (mut a, mut b, mut c) = (image(1, 7), image(2, 7), image(1, 8));
        for x in [&mut a, &mut b, &mut c] {
            set_content_uuid(x).unwrap();
        }
        assert_eq!(a, b, "same content, different linker UUIDs: must agree");
        assert_ne!(
            a[40..56],
            c[40..56],
            "different content must give another UUID"
        );
        assert_eq!(a[46] >> 4, 8, "version 8");
    }

    #[test]
    fn refuses_what_is_not_an_unsigned_macho() {
        assert!(set_content_uuid(&mut [0u8; 64]).is_err());
        let mut signed = image(1, 7);
        signed[32..36].copy_from_slice(&LC_CODE_SIGNATURE.to_le_bytes());
        assert!(set_content_uuid(&mut signed)
            .unwrap_err()
            .contains("signed"));
    }
}

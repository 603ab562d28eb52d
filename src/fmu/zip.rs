//! A ZIP archive (the FMU container), written deterministically: entries in the order given,
//! deflated, every time stamp 1980-01-01 00:00, no extra fields. Only what an FMU needs:
//! files under 4 GiB, at most 65,535 entries (no ZIP64).

use std::io::Write;

/// One file of the archive: its path (with `/`) and bytes.
pub struct Entry {
    pub path: String,
    pub bytes: Vec<u8>,
    /// Unix permission bits (0o644, or 0o755 for the library).
    pub mode: u32,
}

/// The archive's bytes.
pub fn write(entries: &[Entry]) -> Result<Vec<u8>, String> {
    if entries.len() > u16::MAX as usize {
        return Err(format!(
            "{} files: more than a ZIP archive without ZIP64 holds",
            entries.len()
        ));
    }
    let mut out = Vec::new();
    let mut central = Vec::new();
    for e in entries {
        if e.bytes.len() as u64 >= u32::MAX as u64 {
            return Err(format!("{}: over 4 GiB", e.path));
        }
        let mut z = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&e.bytes).map_err(|x| x.to_string())?;
        let packed = z.finish().map_err(|x| x.to_string())?;
        let crc = crc32fast::hash(&e.bytes);
        let offset = out.len() as u32;
        let name = e.path.as_bytes();
        // Local file header.
        out.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        common(&mut out, crc, packed.len(), e.bytes.len(), name.len());
        out.extend_from_slice(name);
        out.extend_from_slice(&packed);
        // Central directory header.
        central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        central.extend_from_slice(&(0x0300u16 | 20).to_le_bytes()); // made by Unix, 2.0
        common(&mut central, crc, packed.len(), e.bytes.len(), name.len());
        central.extend_from_slice(&0u16.to_le_bytes()); // comment length
        central.extend_from_slice(&0u16.to_le_bytes()); // disk number
        central.extend_from_slice(&0u16.to_le_bytes()); // internal attributes
        central.extend_from_slice(&((0o100000 | e.mode) << 16).to_le_bytes());
        central.extend_from_slice(&offset.to_le_bytes());
        central.extend_from_slice(name);
    }
    let at = out.len() as u32;
    out.extend_from_slice(&central);
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    out.extend_from_slice(&[0, 0, 0, 0]); // this disk, the directory's disk
    out.extend_from_slice(&(entries.len() as u16).to_le_bytes());
    out.extend_from_slice(&(entries.len() as u16).to_le_bytes());
    out.extend_from_slice(&(central.len() as u32).to_le_bytes());
    out.extend_from_slice(&at.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    Ok(out)
}

/// The fields the local and central headers share, from "version needed" to "extra length".
fn common(out: &mut Vec<u8>, crc: u32, packed: usize, size: usize, name: usize) {
    out.extend_from_slice(&20u16.to_le_bytes()); // version needed: 2.0
    out.extend_from_slice(&0x0800u16.to_le_bytes()); // flags: names in UTF-8
    out.extend_from_slice(&8u16.to_le_bytes()); // deflate
    out.extend_from_slice(&0u16.to_le_bytes()); // time 00:00
    out.extend_from_slice(&0x0021u16.to_le_bytes()); // date 1980-01-01
    out.extend_from_slice(&crc.to_le_bytes());
    out.extend_from_slice(&(packed as u32).to_le_bytes());
    out.extend_from_slice(&(size as u32).to_le_bytes());
    out.extend_from_slice(&(name as u16).to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes()); // extra length
}

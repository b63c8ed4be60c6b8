//! Shared by the examples: hand-written CDR (little endian) for the two simple
//! message types they use, std_msgs/msg/Float64 and sensor_msgs/msg/JointState,
//! with their ros2msg definitions and RIHS01 type hashes.
//!
//! The library itself never touches CDR; a real recorder gets these bytes from
//! the DDS stack.

#![allow(dead_code)]

/// ros2msg definition of std_msgs/msg/Float64.
pub const FLOAT64_SCHEMA: &str = "float64 data\n";
/// RIHS01 hash of std_msgs/msg/Float64 (Jazzy).
pub const FLOAT64_HASH: &str =
    "RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a";

/// ros2msg definition of sensor_msgs/msg/JointState with its dependencies.
pub const JOINT_STATE_SCHEMA: &str = "std_msgs/Header header\n\
string[] name\n\
float64[] position\n\
float64[] velocity\n\
float64[] effort\n\
================================================================================\n\
MSG: std_msgs/Header\n\
builtin_interfaces/Time stamp\n\
string frame_id\n\
================================================================================\n\
MSG: builtin_interfaces/Time\n\
int32 sec\n\
uint32 nanosec\n";
/// RIHS01 hash of sensor_msgs/msg/JointState (Jazzy).
pub const JOINT_STATE_HASH: &str =
    "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e";

/// CDR little-endian encapsulation header.
const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// A sensor_msgs/msg/JointState.
#[derive(Debug, Clone, PartialEq)]
pub struct JointState {
    pub stamp_sec: i32,
    pub stamp_nanosec: u32,
    pub frame_id: String,
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}

/// CDR writer; alignment counts from the end of the encapsulation header.
struct Writer(Vec<u8>);

impl Writer {
    fn new() -> Self {
        Writer(CDR_LE.to_vec())
    }
    fn align(&mut self, n: usize) {
        while !(self.0.len() - 4).is_multiple_of(n) {
            self.0.push(0);
        }
    }
    fn u32(&mut self, v: u32) {
        self.align(4);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn i32(&mut self, v: i32) {
        self.align(4);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.align(8);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.0.extend_from_slice(s.as_bytes());
        self.0.push(0);
    }
    fn f64_seq(&mut self, v: &[f64]) {
        self.u32(v.len() as u32);
        for x in v {
            self.f64(*x);
        }
    }
}

/// Serializes a std_msgs/msg/Float64.
pub fn encode_float64(v: f64) -> Vec<u8> {
    let mut w = Writer::new();
    w.f64(v);
    w.0
}

/// Serializes a sensor_msgs/msg/JointState.
pub fn encode_joint_state(m: &JointState) -> Vec<u8> {
    let mut w = Writer::new();
    w.i32(m.stamp_sec);
    w.u32(m.stamp_nanosec);
    w.string(&m.frame_id);
    w.u32(m.name.len() as u32);
    for n in &m.name {
        w.string(n);
    }
    w.f64_seq(&m.position);
    w.f64_seq(&m.velocity);
    w.f64_seq(&m.effort);
    w.0
}

/// CDR reader (little endian only).
struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn new(buf: &'a [u8]) -> Result<Self, String> {
        match buf.get(..2) {
            Some([0x00, 0x01]) => Ok(Reader { buf, pos: 4 }),
            _ => Err("not little-endian CDR".into()),
        }
    }
    fn take(&mut self, n: usize, align: usize) -> Result<&'a [u8], String> {
        while !(self.pos - 4).is_multiple_of(align) {
            self.pos += 1;
        }
        let end = self.pos.checked_add(n).ok_or("overflow")?;
        let s = self.buf.get(self.pos..end).ok_or("message too short")?;
        self.pos = end;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32, String> {
        let b = self.take(4, 4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn i32(&mut self) -> Result<i32, String> {
        Ok(self.u32()? as i32)
    }
    fn f64(&mut self) -> Result<f64, String> {
        let b = self.take(8, 8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(f64::from_le_bytes(a))
    }
    fn string(&mut self) -> Result<String, String> {
        let n = self.u32()? as usize;
        let b = self.take(n, 1)?;
        let b = b.strip_suffix(&[0]).ok_or("string without NUL")?;
        String::from_utf8(b.to_vec()).map_err(|e| e.to_string())
    }
    fn f64_seq(&mut self) -> Result<Vec<f64>, String> {
        let n = self.u32()? as usize;
        if n > self.buf.len() {
            return Err("sequence longer than the message".into());
        }
        (0..n).map(|_| self.f64()).collect()
    }
}

/// Deserializes a std_msgs/msg/Float64.
pub fn decode_float64(buf: &[u8]) -> Result<f64, String> {
    Reader::new(buf)?.f64()
}

/// Deserializes a sensor_msgs/msg/JointState.
pub fn decode_joint_state(buf: &[u8]) -> Result<JointState, String> {
    let mut r = Reader::new(buf)?;
    let stamp_sec = r.i32()?;
    let stamp_nanosec = r.u32()?;
    let frame_id = r.string()?;
    let n = r.u32()? as usize;
    if n > buf.len() {
        return Err("sequence longer than the message".into());
    }
    let name = (0..n).map(|_| r.string()).collect::<Result<Vec<_>, _>>()?;
    Ok(JointState {
        stamp_sec,
        stamp_nanosec,
        frame_id,
        name,
        position: r.f64_seq()?,
        velocity: r.f64_seq()?,
        effort: r.f64_seq()?,
    })
}

/// Lower-case hex of `bytes`.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

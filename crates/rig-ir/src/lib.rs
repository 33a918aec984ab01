//! meshrig's interchange types and the one place that reads and writes frames.
//!
//! A frame is `b"MRIG"`, the format version (`u16`, little endian), the payload kind
//! (`u8`), then the payload encoded with bincode 2.0.1 (standard configuration, with a
//! decode limit). Frames are cumulative: each stage's payload holds the previous one, so
//! any intermediate file can be re-run or inspected on its own.
//!
//! Every payload is validated right after decoding ([`Validate`]); downstream code can
//! then rely on indices being in range and coordinates being finite.

mod bounded;
mod frame;
mod types;
mod validate;

pub use frame::{
    decode_frame, decode_payload, encode_frame, encode_unvalidated, peek_header, validate_frame,
    write_unvalidated, Frame, FrameError, Header, Payload, PayloadKind, FORMAT_VERSION, MAGIC,
    MAX_FRAME_BYTES,
};
pub use types::*;
pub use validate::{Validate, ValidationError, NORMALIZED_LIMIT, USER_LIMIT};

/// The scalar type of every coordinate in the interchange format.
pub type Real = f64;

//! The header every message starts with.

use iceoryx2::prelude::ZeroCopySend;

/// Sequence number, simulation tick and publish time of one message.
///
/// `stamp_ns` is `CLOCK_MONOTONIC` at the moment the sender handed the sample to the bus, in
/// nanoseconds. All processes of a set run on one host and share that clock, so a receiver
/// subtracting `stamp_ns` from its own monotonic time gets the latency of that hop.
#[repr(C)]
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    ZeroCopySend,
    bytemuck::Pod,
    bytemuck::Zeroable,
    serde::Serialize,
)]
#[type_name("disasm/Header/v1")]
pub struct Header {
    /// Per-sender counter, starting at 0 and increasing by one per sample sent.
    pub seq: u64,
    /// The simulation (or robot-clock) tick this message belongs to; 1 tick = 1 ms.
    pub tick: u64,
    /// Monotonic publish time in nanoseconds.
    pub stamp_ns: u64,
}

/// A message with a [`Header`], which the bus helpers stamp when they send it.
pub trait Message: Copy + core::fmt::Debug + ZeroCopySend + 'static {
    /// The header of this message.
    fn header(&self) -> &Header;
    /// Mutable access, for the sender to stamp `seq` and `stamp_ns`.
    fn header_mut(&mut self) -> &mut Header;
}

/// Implements [`Message`] for a struct whose first field is `header: Header`.
macro_rules! impl_message {
    ($($ty:ty),+ $(,)?) => {
        $(impl $crate::Message for $ty {
            fn header(&self) -> &$crate::Header {
                &self.header
            }
            fn header_mut(&mut self) -> &mut $crate::Header {
                &mut self.header
            }
        })+
    };
}
pub(crate) use impl_message;

const _: () = assert!(core::mem::size_of::<Header>() == 24);
const _: () = assert!(core::mem::align_of::<Header>() == 8);

//! Simulator control: episode boundaries announced to every participant.

use iceoryx2::prelude::ZeroCopySend;

use crate::header::impl_message;
use crate::{Header, InvalidDiscriminant, wire_enum};

wire_enum! {
    /// What a [`SimControl`] message announces.
    SimControlKind {
        /// The episode ended at `header.tick`; participants finish and exit cleanly.
        EpisodeEnd = 0,
        /// The robot side is going away now (shutdown requested); stop at once.
        Shutdown = 1,
    }
}

/// An announcement from the simulator (or robot driver) to all participants.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("disasm/SimControl/v1")]
pub struct SimControl {
    /// Sequence number, tick, publish time.
    pub header: Header,
    /// The episode's seed.
    pub seed: u64,
    /// Ticks stepped in the episode so far.
    pub ticks: u64,
    /// A [`SimControlKind`] as `u32`.
    pub kind: u32,
    /// Reserved, zero.
    pub reserved: u32,
}

impl SimControl {
    /// The announcement, checked.
    pub fn kind(&self) -> Result<SimControlKind, InvalidDiscriminant> {
        SimControlKind::from_raw(self.kind)
    }
}

impl_message!(SimControl);

const _: () = assert!(core::mem::size_of::<SimControl>() == 24 + 16 + 8);

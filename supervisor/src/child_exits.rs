//! A wake-up for the supervisor's WaitSet when a child exits, so that an exit is
//! noticed at once instead of at the next watch period: SIGCHLD writes a byte to
//! a socket pair (signal-hook's self-pipe, async-signal-safe), whose read end is
//! attached to the WaitSet beside the heartbeat listener. The handler only wakes
//! `lab`; reaping stays with each child's `try_wait`.

use std::io::Read;
use std::os::fd::AsRawFd;
use std::os::unix::net::UnixStream;

use iceoryx2_bb_posix::file_descriptor::{FileDescriptor, FileDescriptorBased};
use iceoryx2_bb_posix::file_descriptor_set::SynchronousMultiplexing;
use signal_hook::SigId;

/// The read end of the SIGCHLD self-pipe, attachable to a WaitSet.
pub struct ChildExits {
    reader: UnixStream,
    fd: FileDescriptor,
    handler: SigId,
}

impl ChildExits {
    /// Installs the SIGCHLD handler; it is removed when this is dropped.
    pub fn install() -> std::io::Result<Self> {
        let (reader, writer) = UnixStream::pair()?;
        reader.set_nonblocking(true)?;
        let fd = FileDescriptor::non_owning_new(reader.as_raw_fd()).ok_or_else(|| {
            std::io::Error::other("the SIGCHLD pipe's file descriptor is not valid")
        })?;
        let handler = signal_hook::low_level::pipe::register(signal_hook::consts::SIGCHLD, writer)?;
        Ok(Self {
            reader,
            fd,
            handler,
        })
    }

    /// Consumes the pending wake-ups (otherwise the WaitSet would wake again at once).
    pub fn clear(&self) {
        let mut buffer = [0u8; 64];
        while matches!((&self.reader).read(&mut buffer), Ok(n) if n > 0) {}
    }
}

impl Drop for ChildExits {
    fn drop(&mut self) {
        signal_hook::low_level::unregister(self.handler);
    }
}

impl std::fmt::Debug for ChildExits {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ChildExits")
            .field("fd", &self.reader.as_raw_fd())
            .finish()
    }
}

impl FileDescriptorBased for ChildExits {
    fn file_descriptor(&self) -> &FileDescriptor {
        &self.fd
    }
}

impl SynchronousMultiplexing for ChildExits {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_exiting_child_makes_the_pipe_readable_and_clear_empties_it() {
        let exits = ChildExits::install().unwrap();
        let mut child = std::process::Command::new("true").spawn().unwrap();
        child.wait().unwrap();
        // The handler may run on another thread: wait for its byte (bounded).
        exits.reader.set_nonblocking(false).unwrap();
        exits
            .reader
            .set_read_timeout(Some(std::time::Duration::from_secs(10)))
            .unwrap();
        let mut byte = [0u8; 1];
        assert!(matches!((&exits.reader).read(&mut byte), Ok(1)));
        exits.reader.set_nonblocking(true).unwrap();
        exits.clear();
        assert!((&exits.reader).read(&mut byte).is_err(), "drained");
    }
}

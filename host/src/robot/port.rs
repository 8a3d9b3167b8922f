//! The serial device as the [`Link`](super::Link) sees it.
//!
//! A device that goes away (a USB adapter pulled, the robot's side of a pty closed) shows up as
//! OS errors that `std` does not categorise (`EIO`, `ENXIO`, `ENODEV` all read as
//! `ErrorKind::Uncategorized`). [`DevicePort`] turns them into [`io::ErrorKind::NotConnected`]
//! here, at the operating-system edge, so that the link decides by [`io::ErrorKind`] alone.
//!
//! It also does not pass `flush` on: on a serial port `flush` is `tcdrain`, which only waits until
//! the bytes have left the UART (a command line takes under 2 ms at 115 200 baud, far below any
//! reply timeout), and `serialport` reports its failure as a bare "flush failed" with the errno
//! dropped. A device that is gone fails the next `write` or `read` with its errno instead.

use std::io::{self, Read, Write};

/// A byte port whose "device gone" errors read as [`io::ErrorKind::NotConnected`].
#[derive(Debug)]
pub struct DevicePort<P>(P);

impl<P> DevicePort<P> {
    /// Wraps `port`.
    pub fn new(port: P) -> Self {
        Self(port)
    }

    /// The wrapped port.
    pub fn into_inner(self) -> P {
        self.0
    }
}

/// `EIO`, `ENXIO`, `ENODEV` (the device or the pty's other side is gone) as `NotConnected`.
fn classify(e: io::Error) -> io::Error {
    match e.raw_os_error() {
        Some(libc::EIO | libc::ENXIO | libc::ENODEV) => {
            io::Error::new(io::ErrorKind::NotConnected, e)
        }
        _ => e,
    }
}

impl<P: Read> Read for DevicePort<P> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.0.read(buf).map_err(classify)
    }
}

impl<P: Write> Write for DevicePort<P> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0.write(buf).map_err(classify)
    }

    /// Nothing to do: see the module docs.
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Failing(i32);

    impl Read for Failing {
        fn read(&mut self, _: &mut [u8]) -> io::Result<usize> {
            Err(io::Error::from_raw_os_error(self.0))
        }
    }

    #[test]
    fn device_gone_errors_are_not_connected() {
        for errno in [libc::EIO, libc::ENXIO, libc::ENODEV] {
            let e = DevicePort::new(Failing(errno)).read(&mut [0; 4]).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::NotConnected, "errno {errno}");
        }
        let e = DevicePort::new(Failing(libc::EAGAIN)).read(&mut [0; 4]).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::WouldBlock);
    }
}

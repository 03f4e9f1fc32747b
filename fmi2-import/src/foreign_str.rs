//! Reading a C string whose pointer came from an FMU, without trusting the pointer.
//!
//! FMUs hand the importer strings (the logger's `instanceName`, `category` and
//! `message`, fmi2GetString's values) that are sometimes NULL and sometimes garbage: a
//! small integer, freed or unmapped memory. `CStr::from_ptr` on such a pointer faults,
//! and a fault inside the importer takes the whole simulation down. Here the kernel
//! copies the bytes instead: it reports an unreadable address as `EFAULT` rather than
//! delivering SIGSEGV.
//!
//! The string is read in chunks that never cross a page boundary, so each chunk is
//! either readable as a whole or not at all, up to the first NUL or a bound the caller
//! sets (the logger's is 64 KiB).
//! The copy is `process_vm_readv` on the own process; where that system call is not
//! permitted (seccomp profiles of some containers answer `ENOSYS` or `EPERM`), each chunk
//! is written into a pipe instead (`write` fails with `EFAULT` on unreadable memory) and
//! read back. Reading costs a system call or two per page: this is for strings, not for
//! the numeric hot path.

use std::ffi::{c_char, c_void};
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// The largest chunk copied at once (a stack buffer): a chunk is also cut at the end of
/// its page, whatever the page size.
const CHUNK: usize = 4096;

/// What a pointer from the FMU held.
#[derive(Clone, PartialEq, Eq, Debug)]
pub enum ForeignStr {
    Null,
    /// Some byte before the first NUL could not be read.
    Unreadable(usize),
    /// The bytes before the NUL; `truncated`: no NUL within the bound, the bytes are the
    /// first that many.
    Text {
        bytes: Vec<u8>,
        truncated: bool,
    },
}

impl ForeignStr {
    /// The text (invalid UTF-8 replaced), or a placeholder naming `what` the pointer was
    /// for: `<null>`, `<unreadable message pointer 0x1>`. A truncated text ends in a note
    /// saying so.
    pub fn render(&self, what: &str) -> String {
        match self {
            ForeignStr::Null => "<null>".into(),
            ForeignStr::Unreadable(address) => {
                format!("<unreadable {what} pointer {address:#x}>")
            }
            ForeignStr::Text { bytes, truncated } => {
                let mut s = String::from_utf8_lossy(bytes).into_owned();
                if *truncated {
                    let n = bytes.len();
                    s.push_str(&format!(" <truncated: no NUL in the first {n} bytes>"));
                }
                s
            }
        }
    }
}

/// How chunks are copied.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Method {
    VmReadv,
    Pipe,
}

/// Set once `process_vm_readv` was refused: every later read goes through a pipe.
static VM_READV_REFUSED: AtomicBool = AtomicBool::new(false);

/// Reads the string at `ptr`, which may be NULL or point anywhere, up to its NUL or
/// `max` bytes. Never faults.
pub fn read(ptr: *const c_char, max: usize) -> ForeignStr {
    let method = if VM_READV_REFUSED.load(Ordering::Relaxed) {
        Method::Pipe
    } else {
        Method::VmReadv
    };
    read_with(ptr, max, method)
}

/// [`read`] starting with `method` (the tests force the pipe).
pub(crate) fn read_with(ptr: *const c_char, max: usize, mut method: Method) -> ForeignStr {
    if ptr.is_null() {
        return ForeignStr::Null;
    }
    let start = ptr as usize;
    let page = page_size();
    let mut pipe = None;
    let mut bytes = Vec::new();
    let mut buf = [0u8; CHUNK];
    while bytes.len() < max {
        let Some(address) = start.checked_add(bytes.len()) else {
            return ForeignStr::Unreadable(start);
        };
        let len = (page - address % page).min(CHUNK).min(max - bytes.len());
        let chunk = &mut buf[..len];
        let copied = match method {
            Method::VmReadv => match vm_readv(address, chunk) {
                Err(e) if e == libc::ENOSYS || e == libc::EPERM => {
                    VM_READV_REFUSED.store(true, Ordering::Relaxed);
                    method = Method::Pipe;
                    through_pipe(&mut pipe, address, chunk)
                }
                other => other.is_ok(),
            },
            Method::Pipe => through_pipe(&mut pipe, address, chunk),
        };
        if !copied {
            return ForeignStr::Unreadable(start);
        }
        if let Some(nul) = chunk.iter().position(|&b| b == 0) {
            bytes.extend_from_slice(&chunk[..nul]);
            return ForeignStr::Text {
                bytes,
                truncated: false,
            };
        }
        bytes.extend_from_slice(chunk);
    }
    ForeignStr::Text {
        bytes,
        truncated: true,
    }
}

fn page_size() -> usize {
    static PAGE: AtomicUsize = AtomicUsize::new(0);
    match PAGE.load(Ordering::Relaxed) {
        0 => {
            // SAFETY: sysconf has no preconditions.
            let p = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
            // A power of two of at least 4096 everywhere; 4096 if sysconf cannot say
            // (a smaller stride than the real page is still correct, only slower).
            let p = usize::try_from(p)
                .ok()
                .filter(|p| p.is_power_of_two() && *p >= CHUNK)
                .unwrap_or(CHUNK);
            PAGE.store(p, Ordering::Relaxed);
            p
        }
        p => p,
    }
}

fn errno() -> i32 {
    std::io::Error::last_os_error().raw_os_error().unwrap_or(0)
}

/// Copies `buf.len()` bytes at `address` (within one page) with `process_vm_readv` on
/// the own process: `Err(errno)` when the kernel cannot (`EFAULT`: unreadable).
fn vm_readv(address: usize, buf: &mut [u8]) -> Result<(), i32> {
    let local = libc::iovec {
        iov_base: buf.as_mut_ptr().cast::<c_void>(),
        iov_len: buf.len(),
    };
    let remote = libc::iovec {
        iov_base: address as *mut c_void,
        iov_len: buf.len(),
    };
    // SAFETY: the local iovec is our writable buffer; the remote one is only read by the
    // kernel, which checks it and fails with EFAULT instead of faulting.
    let n = unsafe { libc::process_vm_readv(libc::getpid(), &local, 1, &remote, 1, 0) };
    match usize::try_from(n) {
        Ok(n) if n == buf.len() => Ok(()),
        // A partial copy within one page: the page went away meanwhile.
        Ok(_) => Err(libc::EFAULT),
        Err(_) => Err(errno()),
    }
}

/// A non-blocking pipe, both ends closed on drop.
struct Pipe {
    read: OwnedFd,
    write: OwnedFd,
}

fn open_pipe() -> Option<Pipe> {
    let mut fds = [0; 2];
    // SAFETY: `fds` has room for the two descriptors.
    if unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC | libc::O_NONBLOCK) } != 0 {
        return None;
    }
    // SAFETY: two fresh descriptors that nothing else owns.
    Some(unsafe {
        Pipe {
            read: OwnedFd::from_raw_fd(fds[0]),
            write: OwnedFd::from_raw_fd(fds[1]),
        }
    })
}

/// Copies through a pipe (opened on first use, per read, so concurrent readers never
/// share one): `write` from `address` fails with `EFAULT` on unreadable memory, `read`
/// brings the bytes into `buf`. A chunk is at most one page, so an empty pipe (its
/// capacity is at least a page) takes it whole. `false` for unreadable, or when no pipe
/// could be made (then the string is not read either: nothing else is fault-free).
fn through_pipe(pipe: &mut Option<Pipe>, address: usize, buf: &mut [u8]) -> bool {
    if pipe.is_none() {
        *pipe = open_pipe();
    }
    let Some(p) = pipe.as_ref() else {
        return false;
    };
    let written = loop {
        // SAFETY: the kernel reads `buf.len()` bytes at `address`, checking the address
        // (EFAULT, never a fault in this process).
        let n = unsafe { libc::write(p.write.as_raw_fd(), address as *const c_void, buf.len()) };
        if n >= 0 || errno() != libc::EINTR {
            break n;
        }
    };
    let Ok(written) = usize::try_from(written) else {
        return false;
    };
    let mut got = 0;
    while got < written {
        // SAFETY: reads into our own buffer, within its length.
        let n = unsafe {
            libc::read(
                p.read.as_raw_fd(),
                buf[got..].as_mut_ptr().cast::<c_void>(),
                written - got,
            )
        };
        match usize::try_from(n) {
            Ok(0) => return false,
            Ok(n) => got += n,
            Err(_) if errno() == libc::EINTR => {}
            Err(_) => return false,
        }
    }
    written == buf.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ptr::null_mut;

    const MAX_LEN: usize = 64 << 10;

    /// Two pages: the first readable and writable, the second PROT_NONE.
    struct Guarded {
        base: *mut u8,
        page: usize,
    }

    impl Guarded {
        fn new() -> Guarded {
            let page = page_size();
            // SAFETY: a fresh anonymous mapping; the second page then made inaccessible.
            unsafe {
                let base = libc::mmap(
                    null_mut(),
                    2 * page,
                    libc::PROT_READ | libc::PROT_WRITE,
                    libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
                    -1,
                    0,
                );
                assert_ne!(base, libc::MAP_FAILED);
                assert_eq!(
                    libc::mprotect(base.cast::<u8>().add(page).cast(), page, libc::PROT_NONE),
                    0
                );
                Guarded {
                    base: base.cast(),
                    page,
                }
            }
        }
        /// `text` (no NUL added) ending right at the guard page.
        fn at_end(&self, text: &[u8]) -> *const c_char {
            assert!(text.len() <= self.page);
            // SAFETY: within the readable first page.
            unsafe {
                let p = self.base.add(self.page - text.len());
                std::ptr::copy_nonoverlapping(text.as_ptr(), p, text.len());
                p.cast()
            }
        }
        fn guard(&self) -> *const c_char {
            // SAFETY: the start of the second page of the mapping (never read here).
            unsafe { self.base.add(self.page).cast() }
        }
    }

    impl Drop for Guarded {
        fn drop(&mut self) {
            // SAFETY: the mapping made in `new`.
            unsafe { libc::munmap(self.base.cast(), 2 * self.page) };
        }
    }

    fn text(s: &str) -> ForeignStr {
        ForeignStr::Text {
            bytes: s.as_bytes().to_vec(),
            truncated: false,
        }
    }

    #[test]
    fn both_methods_read_good_strings_and_refuse_bad_pointers() {
        let g = Guarded::new();
        for method in [Method::VmReadv, Method::Pipe] {
            assert_eq!(read_with(c"hello".as_ptr(), MAX_LEN, method), text("hello"));
            assert_eq!(read_with(c"".as_ptr(), MAX_LEN, method), text(""));
            assert_eq!(
                read_with(std::ptr::null(), MAX_LEN, method),
                ForeignStr::Null
            );
            assert_eq!(
                read_with(std::ptr::without_provenance(1), MAX_LEN, method),
                ForeignStr::Unreadable(1)
            );
            assert_eq!(
                read_with(g.guard(), MAX_LEN, method),
                ForeignStr::Unreadable(g.guard() as usize)
            );
            // A string whose NUL is the last readable byte, and one that runs into the
            // guard page without a NUL.
            assert_eq!(
                read_with(g.at_end(b"edge\0"), MAX_LEN, method),
                text("edge")
            );
            let p = g.at_end(b"no terminator");
            assert_eq!(
                read_with(p, MAX_LEN, method),
                ForeignStr::Unreadable(p as usize)
            );
            // The top of the address space: the page arithmetic must not overflow.
            let top = usize::MAX as *const c_char;
            assert_eq!(
                read_with(top, MAX_LEN, method),
                ForeignStr::Unreadable(usize::MAX)
            );
        }
    }

    #[test]
    fn process_vm_readv_copies_or_is_refused() {
        let mut buf = [0u8; 3];
        match vm_readv(c"abc".as_ptr() as usize, &mut buf) {
            Ok(()) => {
                assert_eq!(&buf, b"abc");
                assert_eq!(vm_readv(8, &mut buf), Err(libc::EFAULT));
            }
            // Then `read` goes through the pipe, which the other tests cover.
            Err(e) if e == libc::ENOSYS || e == libc::EPERM => {
                eprintln!("process_vm_readv is refused here (errno {e})")
            }
            Err(e) => panic!("errno {e}"),
        }
    }

    #[test]
    fn a_string_spanning_pages_is_read_whole_and_a_long_one_is_cut() {
        let mut long = vec![b'a'; 3 * CHUNK + 17];
        long.push(0);
        let mut endless = vec![b'b'; MAX_LEN + 100];
        endless.push(0);
        for method in [Method::VmReadv, Method::Pipe] {
            let got = read_with(long.as_ptr().cast(), MAX_LEN, method);
            assert_eq!(
                got,
                ForeignStr::Text {
                    bytes: long[..long.len() - 1].to_vec(),
                    truncated: false
                }
            );
            match read_with(endless.as_ptr().cast(), MAX_LEN, method) {
                ForeignStr::Text { bytes, truncated } => {
                    assert!(truncated);
                    assert_eq!(bytes.len(), MAX_LEN);
                }
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn placeholders_and_lossy_text() {
        assert_eq!(ForeignStr::Null.render("message"), "<null>");
        assert_eq!(
            ForeignStr::Unreadable(1).render("message"),
            "<unreadable message pointer 0x1>"
        );
        let bad = ForeignStr::Text {
            bytes: b"a\xffb".to_vec(),
            truncated: false,
        };
        assert_eq!(bad.render("message"), "a\u{fffd}b");
        let cut = ForeignStr::Text {
            bytes: b"xy".to_vec(),
            truncated: true,
        };
        assert!(cut.render("message").starts_with("xy <truncated"));
    }
}

//! The Lab Streaming Layer, through liblsl loaded at run time.
//!
//! grasplab implements nothing of LSL's protocol: it opens the reference
//! library, liblsl (1.14 or newer; tested with the 1.18 that the `pylsl` wheel
//! ships), with `libloading` and calls a small part of its C API
//! (`include/lsl/*.h` of liblsl), each function named once in [`Api`].
//!
//! Why at run time: the `lsl` crate vendors liblsl 1.13.1, whose bundled
//! Boost does not compile on glibc >= 2.34; a library loaded when live
//! capture is asked for keeps the rest of grasplab building everywhere, and a
//! machine without liblsl only loses `stream` and `record`.
//!
//! Where the library is looked for, in order ([`candidates`]):
//! 1. `$GRASPLAB_LIBLSL` (a file);
//! 2. the system's library path (`liblsl.so`, `liblsl.so.2`; `.dylib` and
//!    `lsl.dll` elsewhere);
//! 3. next to an installed pylsl: the folder `python3 -c 'import pylsl'` names,
//!    then `site-packages/pylsl/lib` under the usual prefixes.
//!
//! Samples travel as `double64` in both directions, so the values an outlet
//! pushes are the values an inlet pulls, bit for bit.

use std::ffi::{c_char, c_ulong, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use thiserror::Error;

pub use crate::formats::xdf::{channels_of_xml, ChannelMeta};

/// `cft_double64` of liblsl's `lsl_channel_format_t`.
const CFT_DOUBLE64: i32 = 2;
/// `lsl_timeout_error`.
const LSL_TIMEOUT_ERROR: i32 = -1;
/// `lsl_lost_error`.
const LSL_LOST_ERROR: i32 = -2;

/// What can go wrong with LSL.
#[derive(Debug, Error)]
pub enum LslError {
    /// No liblsl could be loaded.
    #[error(
        "liblsl (the Lab Streaming Layer library) was not found; tried: {tried}. Install it (`pip install \
         pylsl` ships it, or liblsl's own package) or set GRASPLAB_LIBLSL to the library file"
    )]
    NotFound {
        /// What was tried and why each failed.
        tried: String,
    },
    /// The library lacks a function grasplab calls (too old a liblsl).
    #[error("{path}: liblsl has no {symbol} (liblsl 1.14 or newer is needed): {reason}")]
    Symbol {
        /// The library file.
        path: String,
        /// The function.
        symbol: &'static str,
        /// What the loader said.
        reason: String,
    },
    /// liblsl refused or failed a call.
    #[error("LSL: {0}")]
    Call(String),
    /// The stream went away (its outlet closed or the network broke).
    #[error("the stream was lost (its outlet closed or the connection broke)")]
    Lost,
}

/// Result of LSL calls.
pub type LslResult<T> = Result<T, LslError>;

type Handle = *mut c_void;

/// The functions of liblsl's C API that grasplab calls, copied out of the
/// library, which the struct keeps loaded for as long as any of them lives.
struct Api {
    library_version: unsafe extern "C" fn() -> i32,
    local_clock: unsafe extern "C" fn() -> f64,
    create_streaminfo: unsafe extern "C" fn(*const c_char, *const c_char, i32, f64, i32, *const c_char) -> Handle,
    destroy_streaminfo: unsafe extern "C" fn(Handle),
    get_name: unsafe extern "C" fn(Handle) -> *const c_char,
    get_type: unsafe extern "C" fn(Handle) -> *const c_char,
    get_source_id: unsafe extern "C" fn(Handle) -> *const c_char,
    get_channel_count: unsafe extern "C" fn(Handle) -> i32,
    get_nominal_srate: unsafe extern "C" fn(Handle) -> f64,
    get_desc: unsafe extern "C" fn(Handle) -> Handle,
    get_xml: unsafe extern "C" fn(Handle) -> *mut c_char,
    destroy_string: unsafe extern "C" fn(*mut c_char),
    append_child: unsafe extern "C" fn(Handle, *const c_char) -> Handle,
    append_child_value: unsafe extern "C" fn(Handle, *const c_char, *const c_char) -> Handle,
    create_outlet: unsafe extern "C" fn(Handle, i32, i32) -> Handle,
    destroy_outlet: unsafe extern "C" fn(Handle),
    push_sample_dtp: unsafe extern "C" fn(Handle, *const f64, f64, i32) -> i32,
    wait_for_consumers: unsafe extern "C" fn(Handle, f64) -> i32,
    have_consumers: unsafe extern "C" fn(Handle) -> i32,
    resolve_all: unsafe extern "C" fn(*mut Handle, u32, f64) -> i32,
    resolve_byprop: unsafe extern "C" fn(*mut Handle, u32, *const c_char, *const c_char, i32, f64) -> i32,
    create_inlet: unsafe extern "C" fn(Handle, i32, i32, i32) -> Handle,
    destroy_inlet: unsafe extern "C" fn(Handle),
    get_fullinfo: unsafe extern "C" fn(Handle, f64, *mut i32) -> Handle,
    open_stream: unsafe extern "C" fn(Handle, f64, *mut i32),
    time_correction: unsafe extern "C" fn(Handle, f64, *mut i32) -> f64,
    pull_chunk_d: unsafe extern "C" fn(Handle, *mut f64, *mut f64, c_ulong, c_ulong, f64, *mut i32) -> c_ulong,
    was_clock_reset: unsafe extern "C" fn(Handle) -> u32,
    // Last, so it is dropped after every pointer above is out of use.
    _lib: libloading::Library,
}

/// A loaded liblsl. Cheap to clone; streams, outlets and inlets keep it loaded.
#[derive(Clone)]
pub struct Lsl {
    api: Arc<Api>,
    path: PathBuf,
}

impl std::fmt::Debug for Lsl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lsl").field("path", &self.path).finish()
    }
}

/// The places liblsl is looked for, in order, each with where it came from.
pub fn candidates() -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    if let Some(p) = std::env::var_os("GRASPLAB_LIBLSL") {
        out.push((PathBuf::from(p), "GRASPLAB_LIBLSL".to_string()));
    }
    let names: &[&str] = if cfg!(target_os = "macos") {
        &["liblsl.dylib", "liblsl.2.dylib"]
    } else if cfg!(windows) {
        &["lsl.dll", "liblsl.dll"]
    } else {
        &["liblsl.so", "liblsl.so.2"]
    };
    for n in names {
        out.push((PathBuf::from(n), "the system library path".to_string()));
    }
    for dir in pylsl_dirs() {
        for n in names {
            out.push((dir.join("lib").join(n), format!("pylsl in {}", dir.display())));
        }
    }
    out
}

/// Folders of installed pylsl packages: the one python3 imports, then the
/// usual site-packages folders.
fn pylsl_dirs() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    // The interpreter knows where its packages are; a failure (no python3,
    // no pylsl) just leaves the globbed folders below.
    if let Ok(out) = std::process::Command::new("python3")
        .args(["-c", "import os, pylsl; print(os.path.dirname(pylsl.__file__))"])
        .stderr(std::process::Stdio::null())
        .output()
    {
        if out.status.success() {
            let s = String::from_utf8_lossy(&out.stdout).trim().to_string();
            if !s.is_empty() {
                dirs.push(PathBuf::from(s));
            }
        }
    }
    let mut roots: Vec<PathBuf> = vec!["/usr/lib".into(), "/usr/local/lib".into(), "/usr/lib64".into()];
    if let Some(home) = std::env::var_os("HOME") {
        roots.push(Path::new(&home).join(".local/lib"));
        // pyenv keeps one tree per Python version.
        if let Ok(rd) = std::fs::read_dir(Path::new(&home).join(".pyenv/versions")) {
            roots.extend(rd.flatten().map(|e| e.path().join("lib")));
        }
    }
    for root in roots {
        let Ok(rd) = std::fs::read_dir(&root) else { continue };
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if !name.starts_with("python3") {
                continue;
            }
            for sub in ["site-packages", "dist-packages"] {
                let d = e.path().join(sub).join("pylsl");
                if d.is_dir() && !dirs.contains(&d) {
                    dirs.push(d);
                }
            }
        }
    }
    dirs
}

/// Copies a function out of the library.
///
/// # Safety
/// `T` must be the function's C signature as liblsl's headers declare it.
unsafe fn sym<T: Copy>(lib: &libloading::Library, path: &Path, name: &'static str) -> LslResult<T> {
    let bytes = format!("{name}\0");
    match lib.get::<T>(bytes.as_bytes()) {
        Ok(s) => Ok(*s),
        Err(e) => Err(LslError::Symbol { path: path.display().to_string(), symbol: name, reason: e.to_string() }),
    }
}

impl Lsl {
    /// Loads liblsl from the first of [`candidates`] that loads.
    pub fn load() -> LslResult<Self> {
        let mut tried = Vec::new();
        let all = candidates();
        let no_pylsl = !all.iter().any(|(_, from)| from.starts_with("pylsl"));
        for (path, from) in all {
            match Self::load_from(&path) {
                Ok(l) => return Ok(l),
                Err(LslError::NotFound { tried: why }) => tried.push(format!("{} ({from}: {why})", path.display())),
                Err(e) => return Err(e),
            }
        }
        if no_pylsl {
            tried.push("an installed pylsl (python3 could not import it; no site-packages/pylsl folder)".to_string());
        }
        Err(LslError::NotFound { tried: tried.join("; ") })
    }

    /// Loads liblsl from one file (or a bare name on the library path).
    pub fn load_from(path: &Path) -> LslResult<Self> {
        // SAFETY: loading a shared library runs its initialisers; liblsl's
        // start its service threads lazily and have no other side effects.
        let lib = unsafe { libloading::Library::new(path) }
            .map_err(|e| LslError::NotFound { tried: short_reason(&e.to_string()) })?;
        // SAFETY: every signature below is liblsl's, from include/lsl/*.h
        // (int32_t = i32, unsigned long = c_ulong, handles are pointers).
        let api = unsafe {
            Api {
                library_version: sym(&lib, path, "lsl_library_version")?,
                local_clock: sym(&lib, path, "lsl_local_clock")?,
                create_streaminfo: sym(&lib, path, "lsl_create_streaminfo")?,
                destroy_streaminfo: sym(&lib, path, "lsl_destroy_streaminfo")?,
                get_name: sym(&lib, path, "lsl_get_name")?,
                get_type: sym(&lib, path, "lsl_get_type")?,
                get_source_id: sym(&lib, path, "lsl_get_source_id")?,
                get_channel_count: sym(&lib, path, "lsl_get_channel_count")?,
                get_nominal_srate: sym(&lib, path, "lsl_get_nominal_srate")?,
                get_desc: sym(&lib, path, "lsl_get_desc")?,
                get_xml: sym(&lib, path, "lsl_get_xml")?,
                destroy_string: sym(&lib, path, "lsl_destroy_string")?,
                append_child: sym(&lib, path, "lsl_append_child")?,
                append_child_value: sym(&lib, path, "lsl_append_child_value")?,
                create_outlet: sym(&lib, path, "lsl_create_outlet")?,
                destroy_outlet: sym(&lib, path, "lsl_destroy_outlet")?,
                push_sample_dtp: sym(&lib, path, "lsl_push_sample_dtp")?,
                wait_for_consumers: sym(&lib, path, "lsl_wait_for_consumers")?,
                have_consumers: sym(&lib, path, "lsl_have_consumers")?,
                resolve_all: sym(&lib, path, "lsl_resolve_all")?,
                resolve_byprop: sym(&lib, path, "lsl_resolve_byprop")?,
                create_inlet: sym(&lib, path, "lsl_create_inlet")?,
                destroy_inlet: sym(&lib, path, "lsl_destroy_inlet")?,
                get_fullinfo: sym(&lib, path, "lsl_get_fullinfo")?,
                open_stream: sym(&lib, path, "lsl_open_stream")?,
                time_correction: sym(&lib, path, "lsl_time_correction")?,
                pull_chunk_d: sym(&lib, path, "lsl_pull_chunk_d")?,
                was_clock_reset: sym(&lib, path, "lsl_was_clock_reset")?,
                _lib: lib,
            }
        };
        quiet_logging(&api._lib);
        Ok(Self { api: Arc::new(api), path: path.to_path_buf() })
    }

    /// The file it was loaded from (as found: a bare name came from the library path).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// liblsl's version, e.g. 118 for 1.18.
    pub fn library_version(&self) -> i32 {
        // SAFETY: no arguments, no state.
        unsafe { (self.api.library_version)() }
    }

    /// LSL's clock (seconds, monotonic; the time base of stamps on this machine).
    pub fn local_clock(&self) -> f64 {
        // SAFETY: no arguments.
        unsafe { (self.api.local_clock)() }
    }

    /// A description of a new stream of `double64` samples.
    pub fn stream_info(
        &self,
        name: &str,
        kind: &str,
        channels: usize,
        nominal_rate: f64,
        source_id: &str,
    ) -> LslResult<StreamInfo> {
        let (n, t, s) = (cstr(name)?, cstr(kind)?, cstr(source_id)?);
        let count = i32::try_from(channels).map_err(|_| LslError::Call(format!("{channels} channels are too many")))?;
        // SAFETY: valid NUL-terminated strings that outlive the call (liblsl copies them).
        let h = unsafe {
            (self.api.create_streaminfo)(n.as_ptr(), t.as_ptr(), count, nominal_rate, CFT_DOUBLE64, s.as_ptr())
        };
        if h.is_null() {
            return Err(LslError::Call(format!(
                "liblsl refused the stream description {name:?} ({channels} channels)"
            )));
        }
        Ok(StreamInfo { lsl: self.clone(), h })
    }

    /// Streams visible on the network within `wait` seconds; with `prop`
    /// (`name`, `type`...) and a value, only those matching, returned as soon
    /// as one is seen.
    pub fn resolve(&self, by: Option<(&str, &str)>, wait: f64) -> LslResult<Vec<StreamInfo>> {
        let mut buf: Vec<Handle> = vec![std::ptr::null_mut(); 64];
        let n = match by {
            Some((prop, value)) => {
                let (p, v) = (cstr(prop)?, cstr(value)?);
                // SAFETY: the buffer holds 64 handles; the strings outlive the call.
                unsafe { (self.api.resolve_byprop)(buf.as_mut_ptr(), 64, p.as_ptr(), v.as_ptr(), 1, wait) }
            }
            // SAFETY: the buffer holds 64 handles.
            None => unsafe { (self.api.resolve_all)(buf.as_mut_ptr(), 64, wait) },
        };
        if n < 0 {
            return Err(LslError::Call(format!("resolving streams failed (error {n})")));
        }
        buf.truncate(n as usize);
        Ok(buf.into_iter().filter(|h| !h.is_null()).map(|h| StreamInfo { lsl: self.clone(), h }).collect())
    }
}

/// liblsl logs its connections at INFO level to stderr, and a closed outlet
/// as an error ("transmission broke off; re-connecting") that grasplab
/// reports in its own words. Unless the user configures liblsl (`LSLAPICFG`,
/// an `lsl_api.cfg` where liblsl looks for one) or asks for its log
/// (`GRASPLAB_LSL_LOG`), only its fatal messages are shown. liblsl reads
/// this before its first use, which is why it is set at load time.
fn quiet_logging(lib: &libloading::Library) {
    let home = std::env::var_os("HOME").map(PathBuf::from).unwrap_or_default();
    let configured = std::env::var_os("LSLAPICFG").is_some()
        || std::env::var_os("GRASPLAB_LSL_LOG").is_some()
        || [PathBuf::from("lsl_api.cfg"), home.join("lsl_api/lsl_api.cfg"), PathBuf::from("/etc/lsl_api/lsl_api.cfg")]
            .iter()
            .any(|p| p.exists());
    if configured {
        return;
    }
    // SAFETY: liblsl's `void lsl_set_config_content(const char *)`; an older
    // liblsl without it just keeps its default logging.
    unsafe {
        if let Ok(f) = lib.get::<unsafe extern "C" fn(*const c_char)>(b"lsl_set_config_content\0") {
            f(c"[log]\nlevel = -3\n".as_ptr());
        }
    }
}

fn short_reason(s: &str) -> String {
    s.lines().next().unwrap_or("").to_string()
}

fn cstr(s: &str) -> LslResult<CString> {
    CString::new(s).map_err(|_| LslError::Call(format!("{s:?} holds a NUL character")))
}

/// A C string from liblsl, copied (it stays owned by liblsl).
fn copied(p: *const c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: liblsl returns NUL-terminated strings that live as long as the object asked.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

/// A stream's description (`lsl_streaminfo`).
pub struct StreamInfo {
    lsl: Lsl,
    h: Handle,
}

// SAFETY: liblsl's stream info objects are plain heap objects without
// thread affinity; grasplab never uses one from two threads at once.
unsafe impl Send for StreamInfo {}

impl std::fmt::Debug for StreamInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StreamInfo").field("name", &self.name()).field("type", &self.kind()).finish()
    }
}

impl Drop for StreamInfo {
    fn drop(&mut self) {
        // SAFETY: the handle is ours and dropped once.
        unsafe { (self.lsl.api.destroy_streaminfo)(self.h) }
    }
}

/// A node of a stream description's XML (`lsl_xml_ptr`), borrowed from its [`StreamInfo`].
pub struct XmlNode<'a> {
    info: &'a StreamInfo,
    h: Handle,
}

impl XmlNode<'_> {
    /// Appends an empty child element and returns it.
    pub fn append_child(&self, name: &str) -> LslResult<XmlNode<'_>> {
        let n = cstr(name)?;
        // SAFETY: `h` is a node of `info`, alive while `info` is.
        let h = unsafe { (self.info.lsl.api.append_child)(self.h, n.as_ptr()) };
        Ok(XmlNode { info: self.info, h })
    }

    /// Appends a child element holding text.
    pub fn append_value(&self, name: &str, value: &str) -> LslResult<()> {
        let (n, v) = (cstr(name)?, cstr(value)?);
        // SAFETY: as above; liblsl copies the strings.
        unsafe { (self.info.lsl.api.append_child_value)(self.h, n.as_ptr(), v.as_ptr()) };
        Ok(())
    }
}

impl StreamInfo {
    /// The stream's name.
    pub fn name(&self) -> String {
        // SAFETY: a live handle.
        copied(unsafe { (self.lsl.api.get_name)(self.h) })
    }

    /// The stream's content type (`Glove`, `EEG`...).
    pub fn kind(&self) -> String {
        // SAFETY: a live handle.
        copied(unsafe { (self.lsl.api.get_type)(self.h) })
    }

    /// The source id the outlet gave.
    pub fn source_id(&self) -> String {
        // SAFETY: a live handle.
        copied(unsafe { (self.lsl.api.get_source_id)(self.h) })
    }

    /// Channels per sample.
    pub fn channel_count(&self) -> usize {
        // SAFETY: a live handle.
        unsafe { (self.lsl.api.get_channel_count)(self.h) }.max(0) as usize
    }

    /// The nominal sampling rate in Hz (0: irregular).
    pub fn nominal_rate(&self) -> f64 {
        // SAFETY: a live handle.
        unsafe { (self.lsl.api.get_nominal_srate)(self.h) }
    }

    /// The root of the stream's free-form description (`<desc>`).
    pub fn desc(&self) -> XmlNode<'_> {
        // SAFETY: a live handle; the node lives inside it.
        XmlNode { info: self, h: unsafe { (self.lsl.api.get_desc)(self.h) } }
    }

    /// The whole description as XML (with `<desc>`, for a full info from an inlet).
    pub fn xml(&self) -> String {
        // SAFETY: a live handle; the returned string is ours to free.
        unsafe {
            let p = (self.lsl.api.get_xml)(self.h);
            let s = copied(p);
            if !p.is_null() {
                (self.lsl.api.destroy_string)(p);
            }
            s
        }
    }

    /// Opens an outlet for this stream.
    pub fn outlet(self) -> LslResult<Outlet> {
        // SAFETY: a live handle; liblsl copies the info. Chunk size 0 and a
        // 360 s buffer are liblsl's defaults.
        let h = unsafe { (self.lsl.api.create_outlet)(self.h, 0, 360) };
        if h.is_null() {
            return Err(LslError::Call(format!("liblsl could not open an outlet for {:?}", self.name())));
        }
        Ok(Outlet { channels: self.channel_count(), lsl: self.lsl.clone(), h })
    }

    /// Opens an inlet on this stream (one found by [`Lsl::resolve`]): a
    /// buffer of `buffer_s` seconds; it does not reconnect, so a closed
    /// outlet is reported as lost.
    pub fn inlet(&self, buffer_s: i32) -> LslResult<Inlet> {
        // SAFETY: a live handle; liblsl copies it. recover = 0: a stream
        // that stops is reported (lsl_lost_error), not waited for.
        let h = unsafe { (self.lsl.api.create_inlet)(self.h, buffer_s, 0, 0) };
        if h.is_null() {
            return Err(LslError::Call(format!("liblsl could not open an inlet on {:?}", self.name())));
        }
        Ok(Inlet { channels: self.channel_count(), lsl: self.lsl.clone(), h })
    }
}

/// A stream this process publishes (`lsl_outlet`).
pub struct Outlet {
    lsl: Lsl,
    h: Handle,
    channels: usize,
}

// SAFETY: liblsl's outlets are thread-safe (its documentation); one owner here.
unsafe impl Send for Outlet {}

impl Drop for Outlet {
    fn drop(&mut self) {
        // SAFETY: the handle is ours and dropped once.
        unsafe { (self.lsl.api.destroy_outlet)(self.h) }
    }
}

impl Outlet {
    /// Pushes one sample with its timestamp (LSL clock), sent at once.
    pub fn push(&self, sample: &[f64], timestamp: f64) -> LslResult<()> {
        if sample.len() != self.channels {
            return Err(LslError::Call(format!("a sample of {} values for {} channels", sample.len(), self.channels)));
        }
        // SAFETY: `sample` holds exactly the channel count of doubles.
        let ec = unsafe { (self.lsl.api.push_sample_dtp)(self.h, sample.as_ptr(), timestamp, 1) };
        if ec < 0 {
            return Err(LslError::Call(format!("pushing a sample failed (error {ec})")));
        }
        Ok(())
    }

    /// Waits up to `timeout` seconds for a consumer; true when one is there.
    pub fn wait_for_consumers(&self, timeout: f64) -> bool {
        // SAFETY: a live handle.
        unsafe { (self.lsl.api.wait_for_consumers)(self.h, timeout) != 0 }
    }

    /// Whether an inlet is connected.
    pub fn have_consumers(&self) -> bool {
        // SAFETY: a live handle.
        unsafe { (self.lsl.api.have_consumers)(self.h) != 0 }
    }
}

/// A stream this process receives (`lsl_inlet`).
pub struct Inlet {
    lsl: Lsl,
    h: Handle,
    channels: usize,
}

// SAFETY: liblsl's inlets may be used from any thread, one at a time; one owner here.
unsafe impl Send for Inlet {}

impl Drop for Inlet {
    fn drop(&mut self) {
        // SAFETY: the handle is ours and dropped once.
        unsafe { (self.lsl.api.destroy_inlet)(self.h) }
    }
}

/// Maps liblsl's error codes; a timeout is no error.
fn check(ec: i32, what: &str) -> LslResult<()> {
    match ec {
        0 | LSL_TIMEOUT_ERROR => Ok(()),
        LSL_LOST_ERROR => Err(LslError::Lost),
        e => Err(LslError::Call(format!("{what} failed (error {e})"))),
    }
}

impl Inlet {
    /// Channels per sample.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The stream's full description (with its `<desc>` metadata).
    pub fn full_info(&self, timeout: f64) -> LslResult<StreamInfo> {
        let mut ec = 0;
        // SAFETY: a live handle and an error slot.
        let h = unsafe { (self.lsl.api.get_fullinfo)(self.h, timeout, &mut ec) };
        check(ec, "reading the stream's description")?;
        if h.is_null() {
            return Err(LslError::Call("the stream's description did not arrive in time".into()));
        }
        Ok(StreamInfo { lsl: self.lsl.clone(), h })
    }

    /// Subscribes to the samples (after this, none is missed).
    pub fn open(&self, timeout: f64) -> LslResult<()> {
        let mut ec = 0;
        // SAFETY: a live handle and an error slot.
        unsafe { (self.lsl.api.open_stream)(self.h, timeout, &mut ec) };
        if ec == LSL_TIMEOUT_ERROR {
            return Err(LslError::Call(format!("the stream did not open within {timeout} s")));
        }
        check(ec, "opening the stream")
    }

    /// The offset to add to the stream's timestamps to put them on this
    /// machine's LSL clock (liblsl's estimate; the first call measures).
    pub fn time_correction(&self, timeout: f64) -> LslResult<f64> {
        let mut ec = 0;
        // SAFETY: a live handle and an error slot.
        let c = unsafe { (self.lsl.api.time_correction)(self.h, timeout, &mut ec) };
        if ec == LSL_TIMEOUT_ERROR {
            return Err(LslError::Call(format!("no clock offset could be measured within {timeout} s")));
        }
        check(ec, "measuring the clock offset")?;
        Ok(c)
    }

    /// Whether the sender's clock was reset since the last call (liblsl's flag).
    pub fn was_clock_reset(&self) -> bool {
        // SAFETY: a live handle.
        unsafe { (self.lsl.api.was_clock_reset)(self.h) != 0 }
    }

    /// Pulls the samples that are there (waiting up to `timeout` s for the
    /// first) into `data` (frame-major) and `stamps` (the sender's clock),
    /// both cleared first; returns the number of samples.
    pub fn pull(&self, data: &mut Vec<f64>, stamps: &mut Vec<f64>, max: usize, timeout: f64) -> LslResult<usize> {
        let nc = self.channels.max(1);
        data.clear();
        data.resize(max * nc, 0.0);
        stamps.clear();
        stamps.resize(max, 0.0);
        let mut ec = 0;
        // SAFETY: `data` holds max * channels doubles and `stamps` max, as told.
        let got = unsafe {
            (self.lsl.api.pull_chunk_d)(
                self.h,
                data.as_mut_ptr(),
                stamps.as_mut_ptr(),
                (max * nc) as c_ulong,
                max as c_ulong,
                timeout,
                &mut ec,
            )
        } as usize;
        let n = (got / nc).min(max);
        data.truncate(n * nc);
        stamps.truncate(n);
        if n == 0 {
            check(ec, "pulling samples")?;
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_library_names_what_was_tried() {
        match Lsl::load_from(Path::new("/nonexistent/liblsl.so")) {
            Err(LslError::NotFound { tried }) => assert!(!tried.is_empty()),
            other => panic!("{other:?}"),
        }
    }
}

//! Driver plug-ins: a vendor driver compiled as a shared library behind the versioned C ABI of
//! `include/tandem_driver.h`, loaded with `libloading` and wrapped as a [`Driver`].

use crate::driver::{Driver, DriverError};
use std::ffi::{c_char, c_void, CString};
use tandem_ipc::{DeviceDescriptor, JointState, MAX_JOINTS};

/// `TANDEM_DRIVER_ABI_VERSION` of the header this shim was built against.
pub const DRIVER_ABI_VERSION: u32 = 1;

type AbiVersionFn = unsafe extern "C" fn() -> u32;
type OpenFn = unsafe extern "C" fn(*const c_char) -> *mut c_void;
type DescriptorFn = unsafe extern "C" fn(*mut c_void, *mut DeviceDescriptor) -> i32;
type ReadFn = unsafe extern "C" fn(*mut c_void, u64, f64, *mut JointState) -> i32;
type WriteFn = unsafe extern "C" fn(*mut c_void, *const f64, u32) -> i32;
type SafeFn = unsafe extern "C" fn(*mut c_void) -> i32;
type CloseFn = unsafe extern "C" fn(*mut c_void);

/// A loaded driver library and its handle.
pub struct PluginDriver {
    // the function pointers below stay valid while `_lib` lives
    _lib: libloading::Library,
    open_fn: OpenFn,
    descriptor_fn: DescriptorFn,
    read_fn: ReadFn,
    write_fn: WriteFn,
    safe_fn: SafeFn,
    close_fn: CloseFn,
    params: CString,
    handle: *mut c_void,
    descriptor: DeviceDescriptor,
    dof: u32,
}

fn sym<T: Copy>(lib: &libloading::Library, name: &[u8], path: &str) -> Result<T, String> {
    // SAFETY: the symbol's type is fixed by the ABI header; a library exporting the name with
    // another signature violates the ABI (checked by version).
    unsafe { lib.get::<T>(name).map(|s| *s) }.map_err(|e| {
        format!(
            "driver {path}: missing symbol {}: {e}",
            String::from_utf8_lossy(&name[..name.len() - 1])
        )
    })
}

impl PluginDriver {
    /// Loads `path` and checks its ABI version; `params_json` is passed to `tandem_driver_open`.
    pub fn load(path: &str, params_json: &str) -> Result<Self, String> {
        // SAFETY: loading a library runs its initialisers; the operator chose this driver.
        let lib = unsafe { libloading::Library::new(path) }
            .map_err(|e| format!("driver {path}: cannot load: {e}"))?;
        let version: AbiVersionFn = sym(&lib, b"tandem_driver_abi_version\0", path)?;
        // SAFETY: no arguments, returns a constant.
        let v = unsafe { version() };
        if v != DRIVER_ABI_VERSION {
            return Err(format!(
                "driver {path}: ABI version {v}, this shim speaks version {DRIVER_ABI_VERSION}"
            ));
        }
        Ok(Self {
            open_fn: sym(&lib, b"tandem_driver_open\0", path)?,
            descriptor_fn: sym(&lib, b"tandem_driver_descriptor\0", path)?,
            read_fn: sym(&lib, b"tandem_driver_read\0", path)?,
            write_fn: sym(&lib, b"tandem_driver_write\0", path)?,
            safe_fn: sym(&lib, b"tandem_driver_safe\0", path)?,
            close_fn: sym(&lib, b"tandem_driver_close\0", path)?,
            _lib: lib,
            params: CString::new(params_json)
                .map_err(|_| "driver params contain a NUL byte".to_string())?,
            handle: std::ptr::null_mut(),
            descriptor: DeviceDescriptor::zeroed(),
            dof: 0,
        })
    }
}

fn rc(r: i32, what: &'static str) -> Result<(), DriverError> {
    if r == 0 {
        Ok(())
    } else {
        Err(DriverError(what.to_string()))
    }
}

impl Driver for PluginDriver {
    fn descriptor(&self) -> DeviceDescriptor {
        self.descriptor
    }
    fn open(&mut self) -> Result<(), DriverError> {
        // SAFETY: params is a valid NUL-terminated string for the call's duration.
        let h = unsafe { (self.open_fn)(self.params.as_ptr()) };
        if h.is_null() {
            return Err(DriverError("tandem_driver_open returned NULL".into()));
        }
        self.handle = h;
        let mut d = DeviceDescriptor::zeroed();
        // SAFETY: handle from open; `d` is a valid, writable DeviceDescriptor (same layout as C).
        rc(
            unsafe { (self.descriptor_fn)(h, &mut d) },
            "tandem_driver_descriptor failed",
        )?;
        if d.dof == 0 || d.dof as usize > MAX_JOINTS {
            return Err(DriverError(format!(
                "driver descriptor dof = {}, allowed 1..={MAX_JOINTS}",
                d.dof
            )));
        }
        self.dof = d.dof;
        self.descriptor = d;
        Ok(())
    }
    fn read(&mut self, now_ns: u64, dt_s: f64, state: &mut JointState) -> Result<(), DriverError> {
        if self.handle.is_null() {
            return Err(DriverError(String::new()));
        }
        // SAFETY: valid handle and writable JointState.
        let r = unsafe { (self.read_fn)(self.handle, now_ns, dt_s, state) };
        if state.count as usize > MAX_JOINTS || state.wrench_count > 6 {
            return Err(DriverError(String::new()));
        }
        rc(r, "")
    }
    fn write(&mut self, torque: &[f64; MAX_JOINTS]) -> Result<(), DriverError> {
        if self.handle.is_null() {
            return Err(DriverError(String::new()));
        }
        // SAFETY: `torque` holds MAX_JOINTS ≥ dof values.
        rc(
            unsafe { (self.write_fn)(self.handle, torque.as_ptr(), self.dof) },
            "",
        )
    }
    fn safe(&mut self) -> Result<(), DriverError> {
        if self.handle.is_null() {
            return Err(DriverError(String::new()));
        }
        // SAFETY: valid handle.
        rc(unsafe { (self.safe_fn)(self.handle) }, "")
    }
    fn close(&mut self) {
        if !self.handle.is_null() {
            // SAFETY: handle from open, closed once.
            unsafe { (self.close_fn)(self.handle) };
            self.handle = std::ptr::null_mut();
        }
    }
}

impl Drop for PluginDriver {
    fn drop(&mut self) {
        self.close();
    }
}

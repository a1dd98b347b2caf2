//! libespeak-ng, opened at run time (`libloading`): agir is never linked against it (it is
//! GPL-3.0+), and builds and runs without it; only `agir speech corpus` needs it installed
//! (`apt-get install espeak-ng`).
//!
//! The library is one global synthesiser, so [`Espeak`] holds a process-wide lock while it
//! lives. Synthesis is synchronous: `espeak_Synth` calls our callback with the samples and the
//! events (WORD with its sample position, PHONEME) before it returns.

use std::ffi::{c_char, c_int, c_uint, c_void, CString};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use crate::error::{Result, SpeechError};

static LOCK: Mutex<()> = Mutex::new(());
/// What the callback collects for the utterance being synthesised.
static COLLECTED: Mutex<Collected> = Mutex::new(Collected {
    samples: Vec::new(),
    events: Vec::new(),
});

struct Collected {
    samples: Vec<i16>,
    events: Vec<Event>,
}

/// A synthesis event the corpus needs.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// A word starts at `sample`; `text_position` is its 1-based character offset in the text.
    Word {
        /// Sample index of the word's start (at the synthesiser's rate).
        sample: usize,
        /// 1-based character position of the word in the text.
        text_position: usize,
    },
    /// A phoneme starts at `sample` (its espeak mnemonic, `_` and `_:` for pauses).
    Phoneme {
        /// Sample index of the phoneme's start.
        sample: usize,
        /// The phoneme's mnemonic.
        name: String,
    },
}

/// espeak-ng's `espeak_EVENT` (speak_lib.h).
#[repr(C)]
struct RawEvent {
    kind: c_int,
    unique_identifier: c_uint,
    text_position: c_int,
    length: c_int,
    audio_position: c_int,
    sample: c_int,
    user_data: *mut c_void,
    id: [u8; 8],
}

const EVENT_LIST_TERMINATED: c_int = 0;
const EVENT_WORD: c_int = 1;
const EVENT_PHONEME: c_int = 7;
const AUDIO_OUTPUT_SYNCHRONOUS: c_int = 2;
const INITIALIZE_PHONEME_EVENTS: c_int = 0x0001;
const INITIALIZE_DONT_EXIT: c_int = 0x8000;
const POS_CHARACTER: c_int = 1;
const CHARS_UTF8: c_uint = 1;
/// `espeak_PARAMETER` values.
const PARAM_RATE: c_int = 1;
const PARAM_VOLUME: c_int = 2;

type SynthCallback = unsafe extern "C" fn(*mut i16, c_int, *mut RawEvent) -> c_int;

unsafe extern "C" fn collect(wav: *mut i16, n: c_int, events: *mut RawEvent) -> c_int {
    let mut c = COLLECTED.lock().unwrap_or_else(|p| p.into_inner());
    if !wav.is_null() && n > 0 {
        // SAFETY: espeak passes `n` valid samples at `wav` for the duration of the call.
        c.samples
            .extend_from_slice(unsafe { std::slice::from_raw_parts(wav, n as usize) });
    }
    let mut e = events;
    // SAFETY: the event list is terminated by an event of type LIST_TERMINATED.
    while !e.is_null() && unsafe { (*e).kind } != EVENT_LIST_TERMINATED {
        let ev = unsafe { &*e };
        let sample = ev.sample.max(0) as usize;
        match ev.kind {
            EVENT_WORD => c.events.push(Event::Word {
                sample,
                text_position: ev.text_position.max(0) as usize,
            }),
            EVENT_PHONEME => {
                let len = ev.id.iter().position(|&b| b == 0).unwrap_or(8);
                c.events.push(Event::Phoneme {
                    sample,
                    name: String::from_utf8_lossy(&ev.id[..len]).into_owned(),
                })
            }
            _ => {}
        }
        e = unsafe { e.add(1) };
    }
    0
}

/// The functions of libespeak-ng that the generator calls.
struct Api {
    synth: unsafe extern "C" fn(
        *const c_void,
        usize,
        c_uint,
        c_int,
        c_uint,
        c_uint,
        *mut c_uint,
        *mut c_void,
    ) -> c_int,
    synchronize: unsafe extern "C" fn() -> c_int,
    set_voice_by_name: unsafe extern "C" fn(*const c_char) -> c_int,
    set_parameter: unsafe extern "C" fn(c_int, c_int, c_int) -> c_int,
    terminate: unsafe extern "C" fn() -> c_int,
}

/// The synthesiser, initialised on a private data directory whose `voices/!v` holds the
/// generated speaker variants.
pub struct Espeak {
    api: Api,
    _lib: libloading::Library,
    sample_rate: u32,
    variants: PathBuf,
    _lock: MutexGuard<'static, ()>,
}

const LIBRARY_NAMES: [&str; 4] = [
    "libespeak-ng.so.1",
    "libespeak-ng.so",
    "libespeak-ng.1.dylib",
    "libespeak-ng.dylib",
];

const DATA_DIRS: [&str; 5] = [
    "/usr/lib/x86_64-linux-gnu/espeak-ng-data",
    "/usr/lib/aarch64-linux-gnu/espeak-ng-data",
    "/usr/share/espeak-ng-data",
    "/usr/local/share/espeak-ng-data",
    "/opt/homebrew/share/espeak-ng-data",
];

const HOW_TO_INSTALL: &str =
    "install espeak-ng (Debian/Ubuntu: `apt-get install espeak-ng`; macOS: `brew install espeak-ng`)";

/// Where the system's espeak-ng data lives (`ESPEAK_DATA_PATH/espeak-ng-data` first).
fn system_data() -> Result<PathBuf> {
    if let Some(p) = std::env::var_os("ESPEAK_DATA_PATH") {
        let p = PathBuf::from(p).join("espeak-ng-data");
        if p.join("phontab").exists() {
            return Ok(p);
        }
    }
    DATA_DIRS
        .iter()
        .map(PathBuf::from)
        .find(|p| p.join("phontab").exists())
        .ok_or_else(|| {
            SpeechError::Espeak(format!(
                "no espeak-ng-data directory found (looked in $ESPEAK_DATA_PATH and {}): {HOW_TO_INSTALL}",
                DATA_DIRS.join(", ")
            ))
        })
}

/// Builds `<dir>/espeak-ng-data`: links to the system data, with a writable `voices/!v`.
fn private_data(dir: &Path, system: &Path) -> Result<PathBuf> {
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |e| SpeechError::io(&p, e)
    };
    let data = dir.join("espeak-ng-data");
    let voices = data.join("voices");
    let variants = voices.join("!v");
    std::fs::create_dir_all(&variants).map_err(io(&variants))?;
    let link = |from: &Path, to: &Path| -> Result<()> {
        if to.symlink_metadata().is_ok() {
            return Ok(());
        }
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(from, to).map_err(io(to))
        }
        #[cfg(not(unix))]
        {
            let _ = from;
            Err(SpeechError::Espeak(format!(
                "cannot link {}: the corpus generator needs a Unix system",
                to.display()
            )))
        }
    };
    for entry in std::fs::read_dir(system).map_err(io(system))? {
        let entry = entry.map_err(io(system))?;
        if entry.file_name() != "voices" {
            link(&entry.path(), &data.join(entry.file_name()))?;
        }
    }
    let system_voices = system.join("voices");
    if let Ok(entries) = std::fs::read_dir(&system_voices) {
        for entry in entries.flatten() {
            if entry.file_name() != "!v" {
                link(&entry.path(), &voices.join(entry.file_name()))?;
            }
        }
    }
    Ok(variants)
}

impl Espeak {
    /// Loads libespeak-ng and initialises it on a private data directory under `work_dir`
    /// (created; the caller removes it). Waits for any other [`Espeak`] of the process to end.
    pub fn open(work_dir: &Path) -> Result<Espeak> {
        let lock = LOCK.lock().unwrap_or_else(|p| p.into_inner());
        let system = system_data()?;
        let variants = private_data(work_dir, &system)?;
        // SAFETY: loading a shared library runs its initialisers; libespeak-ng's are benign.
        let lib = LIBRARY_NAMES
            .iter()
            .find_map(|name| unsafe { libloading::Library::new(name) }.ok())
            .ok_or_else(|| {
                SpeechError::Espeak(format!(
                    "cannot load libespeak-ng (tried {}): {HOW_TO_INSTALL}",
                    LIBRARY_NAMES.join(", ")
                ))
            })?;
        let missing = |e: libloading::Error| SpeechError::Espeak(format!("libespeak-ng: {e}"));
        // SAFETY: the signatures are speak_lib.h's, stable since espeak 1.x.
        let (api, rate) = unsafe {
            let initialize: libloading::Symbol<
                unsafe extern "C" fn(c_int, c_int, *const c_char, c_int) -> c_int,
            > = lib.get(b"espeak_Initialize\0").map_err(missing)?;
            let set_callback: libloading::Symbol<unsafe extern "C" fn(SynthCallback)> =
                lib.get(b"espeak_SetSynthCallback\0").map_err(missing)?;
            let api = Api {
                synth: *lib.get(b"espeak_Synth\0").map_err(missing)?,
                synchronize: *lib.get(b"espeak_Synchronize\0").map_err(missing)?,
                set_voice_by_name: *lib.get(b"espeak_SetVoiceByName\0").map_err(missing)?,
                set_parameter: *lib.get(b"espeak_SetParameter\0").map_err(missing)?,
                terminate: *lib.get(b"espeak_Terminate\0").map_err(missing)?,
            };
            let path = CString::new(work_dir.to_string_lossy().as_bytes())
                .map_err(|_| SpeechError::Espeak("the work directory's path holds a NUL".into()))?;
            let rate = initialize(
                AUDIO_OUTPUT_SYNCHRONOUS,
                0,
                path.as_ptr(),
                INITIALIZE_PHONEME_EVENTS | INITIALIZE_DONT_EXIT,
            );
            if rate <= 0 {
                return Err(SpeechError::Espeak(format!(
                    "espeak_Initialize failed on {} ({rate})",
                    work_dir.display()
                )));
            }
            set_callback(collect);
            (api, rate as u32)
        };
        Ok(Espeak {
            api,
            _lib: lib,
            sample_rate: rate,
            variants,
            _lock: lock,
        })
    }

    /// The synthesiser's sample rate (22,050 Hz for espeak-ng's own voices).
    pub fn sample_rate(&self) -> u32 {
        self.sample_rate
    }

    /// Writes a voice variant file `name` (espeak's variant syntax) for [`Espeak::synthesise`].
    pub fn write_variant(&self, name: &str, text: &str) -> Result<()> {
        let path = self.variants.join(name);
        std::fs::write(&path, text).map_err(|e| SpeechError::io(&path, e))
    }

    /// Synthesises `text` with `voice` (e.g. `en-us+agir3`) at `rate` words per minute:
    /// its samples and its events.
    pub fn synthesise(
        &mut self,
        text: &str,
        voice: &str,
        rate: u32,
    ) -> Result<(Vec<i16>, Vec<Event>)> {
        {
            let mut c = COLLECTED.lock().unwrap_or_else(|p| p.into_inner());
            c.samples.clear();
            c.events.clear();
        }
        let voice_c = CString::new(voice)
            .map_err(|_| SpeechError::Espeak(format!("bad voice name {voice:?}")))?;
        let text_c = CString::new(text)
            .map_err(|_| SpeechError::Espeak(format!("text holds a NUL: {text:?}")))?;
        // SAFETY: the pointers outlive the synchronous calls; the callback is ours.
        unsafe {
            let r = (self.api.set_voice_by_name)(voice_c.as_ptr());
            if r != 0 {
                return Err(SpeechError::Espeak(format!(
                    "voice {voice:?} was refused ({r}): is espeak-ng's English installed?"
                )));
            }
            (self.api.set_parameter)(PARAM_RATE, rate as c_int, 0);
            // Volume 100 can clip; the generator normalises the peak afterwards.
            (self.api.set_parameter)(PARAM_VOLUME, 60, 0);
            let r = (self.api.synth)(
                text_c.as_ptr().cast(),
                text.len() + 1,
                0,
                POS_CHARACTER,
                0,
                CHARS_UTF8,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
            );
            if r != 0 {
                return Err(SpeechError::Espeak(format!("espeak_Synth failed ({r})")));
            }
            (self.api.synchronize)();
        }
        let mut c = COLLECTED.lock().unwrap_or_else(|p| p.into_inner());
        Ok((
            std::mem::take(&mut c.samples),
            std::mem::take(&mut c.events),
        ))
    }
}

impl Drop for Espeak {
    fn drop(&mut self) {
        // SAFETY: no synthesis is in flight (synthesis is synchronous and we hold the lock).
        unsafe {
            (self.api.terminate)();
        }
    }
}

//! Profiles under valgrind's callgrind: where the native run's and the .fmu's instructions go.

use super::format::ms;
use super::phase::{Phase, measure, shown};
use std::collections::HashMap;
use std::path::Path;
use std::process::{Command, Stdio};

/// One profile, as the report shows it.
pub struct Hotspots {
    pub road: String,
    /// The .fmu at 10 ms communication steps.
    pub fmu: bool,
    /// Another .fmu profile (not paired with the native one).
    pub extra: bool,
    /// The run generated its own road.
    pub own_road: bool,
    /// Simulated seconds profiled.
    pub t: f64,
    pub title: String,
    pub command: String,
    pub total: u64,
    pub rows: Vec<(String, u64)>,
    /// Symbol, exclusive and inclusive instructions.
    pub by_symbol: Vec<(String, u64, u64)>,
}

/// Where a Rust source line sits: `Type::function` of the nearest enclosing `fn`.
struct SourceIndex {
    files: HashMap<String, Vec<(usize, String)>>,
}

impl SourceIndex {
    fn new() -> Self {
        SourceIndex {
            files: HashMap::new(),
        }
    }

    fn function_at(&mut self, path: &str, line: usize) -> Option<String> {
        let defs = self.files.entry(path.to_string()).or_insert_with(|| {
            let text = std::fs::read_to_string(path).unwrap_or_default();
            let mut defs = Vec::new();
            let mut current_impl: Option<String> = None;
            for (i, l) in text.lines().enumerate() {
                let indent = l.len() - l.trim_start().len();
                let t = l.trim_start();
                if indent == 0 && (t.starts_with("impl") || t.starts_with("unsafe impl")) {
                    let head = t.split('{').next().unwrap_or("");
                    let head = head.rsplit(" for ").next().unwrap_or(head);
                    let head = head
                        .trim_start_matches("unsafe ")
                        .trim_start_matches("impl");
                    // drop the impl's own generics
                    let head = if head.starts_with('<') {
                        let mut depth = 0;
                        let mut end = 0;
                        for (j, c) in head.char_indices() {
                            match c {
                                '<' => depth += 1,
                                '>' => {
                                    depth -= 1;
                                    if depth == 0 {
                                        end = j + 1;
                                        break;
                                    }
                                }
                                _ => {}
                            }
                        }
                        &head[end..]
                    } else {
                        head
                    };
                    let name: String = head
                        .trim()
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect();
                    current_impl = (!name.is_empty()).then_some(name);
                } else if indent == 0 && t.starts_with('}') {
                    current_impl = None;
                }
                if let Some(pos) = t.find("fn ") {
                    let before = &t[..pos];
                    let is_def = before.split_whitespace().all(|w| {
                        [
                            "pub",
                            "pub(crate)",
                            "pub(super)",
                            "const",
                            "unsafe",
                            "extern",
                            "\"C\"",
                            "async",
                        ]
                        .contains(&w)
                    });
                    if is_def {
                        let name: String = t[pos + 3..]
                            .chars()
                            .take_while(|c| c.is_alphanumeric() || *c == '_')
                            .collect();
                        if !name.is_empty() {
                            let full = match (&current_impl, indent) {
                                (Some(ty), i) if i > 0 => format!("{ty}::{name}"),
                                _ => name,
                            };
                            defs.push((i + 1, full));
                        }
                    }
                }
            }
            defs
        });
        defs.iter()
            .rev()
            .find(|(l, _)| *l <= line)
            .map(|(_, n)| n.clone())
    }
}

fn demangled_short(sym: &str) -> String {
    // "hpis::sim::Simulation::advance" -> keep; strip hashes like "::h0123..." if any
    let s = sym.split(" [").next().unwrap_or(sym);
    match s.rfind("::h") {
        Some(i) if s[i + 3..].chars().all(|c| c.is_ascii_hexdigit()) && s.len() - i > 10 => {
            s[..i].to_string()
        }
        _ => s.to_string(),
    }
}

/// Exclusive instruction counts of a callgrind profile, attributed to the Rust function each
/// source line belongs to (inlined code included, through the line tables), or to the symbol
/// for code without sources (libm, libc).
type Profile = (u64, Vec<(String, u64)>, Vec<(String, u64, u64)>);

fn parse_callgrind(path: &Path, root: &Path) -> Result<Profile, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut file_names: HashMap<String, String> = HashMap::new();
    let mut fn_names: HashMap<String, String> = HashMap::new();
    let resolve = |table: &mut HashMap<String, String>, spec: &str| -> String {
        let spec = spec.trim();
        if let Some(rest) = spec.strip_prefix('(')
            && let Some((id, name)) = rest.split_once(')')
        {
            let name = name.trim();
            if name.is_empty() {
                return table.get(id).cloned().unwrap_or_default();
            }
            table.insert(id.to_string(), name.to_string());
            return name.to_string();
        }
        spec.to_string()
    };
    let mut cur_fl = String::new();
    let mut cur_file = String::new();
    let mut cur_fn = String::new();
    let mut last: i64 = 0;
    let mut skip_cost = false;
    let mut costs: HashMap<(String, String, i64), u64> = HashMap::new();
    let mut call_costs: HashMap<String, u64> = HashMap::new();
    let mut total = 0u64;
    for line in text.lines() {
        if let Some(s) = line.strip_prefix("fl=") {
            cur_fl = resolve(&mut file_names, s);
            cur_file = cur_fl.clone();
        } else if let Some(s) = line
            .strip_prefix("fi=")
            .or_else(|| line.strip_prefix("fe="))
        {
            cur_file = resolve(&mut file_names, s);
        } else if let Some(s) = line.strip_prefix("fn=") {
            cur_fn = resolve(&mut fn_names, s);
            cur_file = cur_fl.clone();
        } else if let Some(s) = line
            .strip_prefix("cfi=")
            .or_else(|| line.strip_prefix("cfl="))
        {
            resolve(&mut file_names, s);
        } else if let Some(s) = line.strip_prefix("cfn=") {
            resolve(&mut fn_names, s);
        } else if line.starts_with("calls=") {
            skip_cost = true;
        } else if line
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_digit() || c == '+' || c == '-' || c == '*')
        {
            let mut w = line.split_whitespace();
            let pos = w.next().unwrap_or("*");
            let p = if pos == "*" {
                last
            } else if let Some(d) = pos.strip_prefix('+') {
                last + d.parse::<i64>().unwrap_or(0)
            } else if let Some(d) = pos.strip_prefix('-') {
                last - d.parse::<i64>().unwrap_or(0)
            } else {
                pos.parse::<i64>().unwrap_or(0)
            };
            last = p;
            let c: u64 = w.next().and_then(|x| x.parse().ok()).unwrap_or(0);
            if skip_cost {
                skip_cost = false;
                *call_costs.entry(cur_fn.clone()).or_default() += c;
                continue;
            }
            total += c;
            *costs
                .entry((cur_fn.clone(), cur_file.clone(), p))
                .or_default() += c;
        } else if line.starts_with("jump=") || line.starts_with("jcnd=") {
            // jump counts carry no instruction cost
        }
    }
    let root_s = root.display().to_string();
    let mut index = SourceIndex::new();
    let mut labels: HashMap<String, u64> = HashMap::new();
    let mut symbols: HashMap<String, u64> = HashMap::new();
    for ((func, file, line), c) in costs {
        *symbols.entry(demangled_short(&func)).or_default() += c;
        let label = if file.starts_with(&root_s) {
            let rel = file
                .strip_prefix(&root_s)
                .unwrap_or(&file)
                .trim_start_matches('/');
            match index.function_at(&file, line.max(0) as usize) {
                Some(f) => format!("`{f}` ({rel})"),
                None => format!("{rel} (no line information)"),
            }
        } else if let Some(i) = file.find("/library/") {
            format!(
                "std/core `{}` (inlined into `{}`)",
                &file[i + 9..],
                demangled_short(&func)
            )
        } else {
            format!(
                "`{}` ({})",
                demangled_short(&func),
                file.rsplit('/').next().unwrap_or(&file)
            )
        };
        *labels.entry(label).or_default() += c;
    }
    let mut rows: Vec<(String, u64)> = labels.into_iter().collect();
    rows.sort_by_key(|r| std::cmp::Reverse(r.1));
    let mut inclusive: HashMap<String, u64> = HashMap::new();
    for (f, c) in call_costs {
        *inclusive.entry(demangled_short(&f)).or_default() += c;
    }
    let mut syms: Vec<(String, u64, u64)> = symbols
        .into_iter()
        .map(|(name, ex)| {
            let inc = ex + inclusive.get(&name).copied().unwrap_or(0);
            (name, ex, inc)
        })
        .collect();
    syms.sort_by_key(|r| std::cmp::Reverse(r.1));
    Ok((total, rows, syms))
}

/// Profiles one S2 run at dt = 5 ms: native, or the .fmu at `fmu`'s communication step; on
/// the shared road or, if `own_road`, the run's own.
#[allow(clippy::too_many_arguments)]
pub fn profile(
    phases: &mut Vec<Phase>,
    root: &Path,
    out_dir: &Path,
    exe: &Path,
    road: &str,
    t: f64,
    fmu: Option<(&Path, f64)>,
    own_road: bool,
) -> Result<Hotspots, String> {
    let what = match fmu {
        Some((_, comm)) => format!("fmu{}ms", (comm * 1e3).round()),
        None => "native".into(),
    };
    let mode = if own_road { "-own" } else { "" };
    let out = out_dir.join(format!("callgrind.{what}-S2-{road}{mode}.out"));
    let mut cmd = Command::new("valgrind");
    // From the root, with the output relative to it: the report shows the command as run.
    cmd.current_dir(root);
    let out_arg = out.strip_prefix(root).unwrap_or(&out);
    // Only the run itself (not the process start, nor unpacking and loading the .fmu).
    let collect = if fmu.is_some() {
        "fmu_once"
    } else {
        "native_once"
    };
    cmd.args([
        "--tool=callgrind",
        &format!("--toggle-collect=*{collect}*"),
        &format!("--callgrind-out-file={}", out_arg.display()),
    ])
    .arg(exe)
    .args([
        "profile",
        "--layout",
        "S2",
        "--road",
        road,
        "--dt",
        "0.005",
        "--t",
        &format!("{t}"),
    ]);
    if let Some((f, comm)) = fmu {
        cmd.arg("--fmu").arg(f).args(["--comm", &format!("{comm}")]);
    }
    if own_road {
        cmd.args(["--road-mode", "own"]);
    }
    cmd.stdout(Stdio::null()).stderr(Stdio::null());
    let command = shown(&cmd, root);
    let label = match fmu {
        Some((_, comm)) => format!(
            "callgrind, .fmu via the importer at {}, S2 {road} road{}",
            ms(comm),
            if own_road { ", own road" } else { "" }
        ),
        None => format!("callgrind, native S2 {road} road"),
    };
    let generated = if own_road {
        "own road, generated during the run"
    } else {
        "shared, generated before the profiled run"
    };
    measure(phases, root, &label, &mut cmd, false)?;
    let (total, rows, by_symbol) = parse_callgrind(&out, root)?;
    Ok(Hotspots {
        road: road.to_string(),
        // The native-vs-.fmu comparison pairs the 10 ms profiles on the shared road.
        fmu: !own_road && fmu.is_some_and(|(_, c)| (c - 0.01).abs() < 1e-12),
        extra: own_road || fmu.is_some_and(|(_, c)| (c - 0.01).abs() >= 1e-12),
        own_road,
        t,
        title: match fmu {
            Some((_, comm)) => format!(
                ".fmu via the importer, S2, {road} road ({generated}), dt = 5 ms, {} \
                 communication steps, {t} s",
                ms(comm)
            ),
            None => format!("native S2, {road} road ({generated}), dt = 5 ms, {t} s"),
        },
        command,
        total,
        rows,
        by_symbol,
    })
}

// ------------------------------------------------------------------------------- formatting

/// Every profile of the report, in order: native on both roads, the .fmu at 10 ms
/// communication steps on both (where the FMI layers' share goes), the .fmu generating its own
/// road (what that costs) and at 1 ms steps (every call ends inside an internal step). A
/// profile that fails is left out with a message.
pub fn profiles(
    phases: &mut Vec<Phase>,
    root: &Path,
    out_dir: &Path,
    exe: &Path,
    fmu: &Path,
    t: f64,
) -> Vec<Hotspots> {
    // The shares do not depend on the duration; 60 s keeps valgrind quick.
    let t60 = t.min(60.0);
    let runs = [
        ("default", t60, None, false),
        ("kernel", t60, None, false),
        ("default", t60, Some((fmu, 0.01)), false),
        ("kernel", t60, Some((fmu, 0.01)), false),
        ("kernel", t60, Some((fmu, 0.01)), true),
        ("default", t.min(20.0), Some((fmu, 0.001)), false),
    ];
    let mut hot = Vec::new();
    for (road, t, fmu, own_road) in runs {
        match profile(phases, root, out_dir, exe, road, t, fmu, own_road) {
            Ok(h) => hot.push(h),
            Err(e) => eprintln!("bench: profiling skipped: {e}"),
        }
    }
    hot
}

"""The libm question (issue 21): what the target's libm changes, and what fotsm does about it.

Three measurements, each printed as a table:

1. `arguments`: the elementary functions the exported laws call (exp, pow, sin, cos, tanh, log),
   with the arguments they really get (at most 20000 distinct ones of each, a seeded sample): the laws' C, built for the host with each call traced,
   along closed loops of the paper's Cases 1-4 and the two-link arm (both joint-space laws),
   T = 2 s. The distinct arguments are evaluated by host glibc (Python's math, ctypes for the
   float functions), by newlib on the emulated Cortex-M4F (benchmarks/c/libm_probe.c under
   qemu-system-arm) and by mpmath (the exact value, rounded): the share of arguments where
   newlib and glibc differ, and each one's largest error in ulp.
2. `prototype`: option (a) of the issue, fotsm's own exp and log in plain IEEE arithmetic, as
   numba kernels (Cody-Waite reduction by ln 2, a rational remainder as in fdlibm): their error
   in ulp against mpmath over the laws' ranges, and their speed in a numba loop beside np.exp
   and np.log (the same loop, the same run).
3. `perturbation`: option (b): the host C with every traced call's result moved by one ulp, up
   or down at random, at the share of arguments measured in 1 (seeds 1-3), over the paper's
   T = 10 s, in the SIL closed loop beside the same C unmoved (in double the engine's run): how
   far status, t_conv (in samples) and the band move, and how far u moves open loop on the same
   measurements (as a share of the run's largest |u|); beside it the yardstick of
   benchmarks/agreement.py, the run from x0 one ulp away. The PIL tolerance
   (`fotsm.export.pil.TOLERANCES`) is set above the largest of these.

Run: .venv/bin/python benchmarks/libm.py [--section arguments|prototype|perturbation] [--seeds 3] [--T 10]
"""

from __future__ import annotations

import argparse
import ctypes
import dataclasses
import math
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

import fotsm
from fotsm.export import c_files
from fotsm.export.files import CFiles
from fotsm.export.pil import QEMU, TARGET_FILES, TOLERANCES
from fotsm.export.toolchains import CORTEX_M4, build_shared, tool
from fotsm.export.verify import CController, closed_loop, engine_run, loop_metrics, record, trajectory_samples

FUNCTIONS = ("exp", "pow", "sin", "cos", "tanh", "log")
#: At most this many distinct arguments of each function are evaluated (a seeded sample).
PER_FUNCTION = 20000
CALL = re.compile(r"\b(exp|pow|sin|cos|tanh|log)(f?)\s*\(")

#: C put after the includes of the law's source: every traced function's double and float
#: version, recording (function, a, b) and moving the result by one ulp at the rate set.
WRAPPERS = """
#define TRACE_CAPACITY 3000000
static double trace_a[TRACE_CAPACITY], trace_b[TRACE_CAPACITY];
static int trace_f[TRACE_CAPACITY];
static long trace_n;
static unsigned long long random_state = 1u;
static double perturb_rate;
long trace_count(void) { return trace_n; }
double *trace_first(void) { return trace_a; }
double *trace_second(void) { return trace_b; }
int *trace_function(void) { return trace_f; }
void trace_restart(unsigned long long seed, double rate) { trace_n = 0; random_state = seed * 2654435761u + 1u; perturb_rate = rate; }
static double uniform(void)
{
    random_state ^= random_state << 13; random_state ^= random_state >> 7; random_state ^= random_state << 17;
    return (double)(random_state >> 11) / 9007199254740992.0;
}
static void traced(int f, double a, double b)
{
    if (trace_n < TRACE_CAPACITY) { trace_f[trace_n] = f; trace_a[trace_n] = a; trace_b[trace_n] = b; ++trace_n; }
}
static double moved(double r) { return uniform() < perturb_rate ? nextafter(r, uniform() < 0.5 ? -INFINITY : INFINITY) : r; }
static float movedf(float r) { return uniform() < perturb_rate ? nextafterf(r, uniform() < 0.5 ? -INFINITY : INFINITY) : r; }
__attribute__((unused)) static double traced_exp(double a) { traced(0, a, 0.0); return moved(exp(a)); }
__attribute__((unused)) static double traced_pow(double a, double b) { traced(1, a, b); return moved(pow(a, b)); }
__attribute__((unused)) static double traced_sin(double a) { traced(2, a, 0.0); return moved(sin(a)); }
__attribute__((unused)) static double traced_cos(double a) { traced(3, a, 0.0); return moved(cos(a)); }
__attribute__((unused)) static double traced_tanh(double a) { traced(4, a, 0.0); return moved(tanh(a)); }
__attribute__((unused)) static double traced_log(double a) { traced(5, a, 0.0); return moved(log(a)); }
__attribute__((unused)) static float traced_expf(float a) { traced(0, (double)a, 0.0); return movedf(expf(a)); }
__attribute__((unused)) static float traced_powf(float a, float b) { traced(1, (double)a, (double)b); return movedf(powf(a, b)); }
__attribute__((unused)) static float traced_sinf(float a) { traced(2, (double)a, 0.0); return movedf(sinf(a)); }
__attribute__((unused)) static float traced_cosf(float a) { traced(3, (double)a, 0.0); return movedf(cosf(a)); }
__attribute__((unused)) static float traced_tanhf(float a) { traced(4, (double)a, 0.0); return movedf(tanhf(a)); }
__attribute__((unused)) static float traced_logf(float a) { traced(5, (double)a, 0.0); return movedf(logf(a)); }
"""
DECLARATIONS = """
long trace_count(void);
double *trace_first(void);
double *trace_second(void);
int *trace_function(void);
void trace_restart(unsigned long long seed, double rate);
"""


def experiments(T: float) -> dict[str, fotsm.Experiment]:
    runs = {f"Case {case}": fotsm.paper_case(case).replace(T=T) for case in (1, 2, 3, 4)}
    for kind in ("decentralised-model-free", "multi-joint-model-based"):
        runs[f"arm, {kind}"] = fotsm.manipulator_experiment(kind, T=T)
    return runs


def traced_controller(files: CFiles, folder: Path) -> CController:
    """The law's C with every elementary function traced (and perturbable), built for the host."""
    include = f'#include "{files.name}.h"\n'
    source = files.source.replace(include, include + WRAPPERS, 1)
    body_start = source.index(WRAPPERS) + len(WRAPPERS)
    source = source[:body_start] + CALL.sub(lambda m: f"traced_{m.group(1)}{m.group(2)}(", source[body_start:])
    traced = dataclasses.replace(files, source=source, declarations=files.declarations + DECLARATIONS)
    return CController(traced, build_shared(traced, folder))


def traced_arguments(c: CController) -> np.ndarray:
    """(function, a, b) rows of the calls traced since the last restart."""
    n = int(c.lib.trace_count())
    if n == 0:
        return np.zeros((0, 3))
    ffi = c.ffi
    rows = np.empty((n, 3))
    rows[:, 0] = np.frombuffer(ffi.buffer(c.lib.trace_function(), 4 * n), dtype=np.int32)
    rows[:, 1] = np.frombuffer(ffi.buffer(c.lib.trace_first(), 8 * n), dtype=np.float64)
    rows[:, 2] = np.frombuffer(ffi.buffer(c.lib.trace_second(), 8 * n), dtype=np.float64)
    return rows


def law_arguments(folder: Path) -> np.ndarray:
    """The distinct (function, a, b) the laws call along the runs of `experiments()`."""
    found = []
    for label, run in experiments(2.0).items():
        c = traced_controller(c_files(run.controller, "law"), folder / label.replace(" ", "_").replace(",", ""))
        c.lib.trace_restart(1, 0.0)
        closed_loop(run, c)
        found.append(traced_arguments(c))
    distinct = np.unique(np.concatenate(found), axis=0)
    generator = np.random.default_rng(5)
    kept = [
        generator.choice(rows, size=min(rows.size, PER_FUNCTION), replace=False)
        for rows in (np.flatnonzero(distinct[:, 0] == f) for f in range(len(FUNCTIONS)))
    ]
    return distinct[np.sort(np.concatenate(kept))]


def newlib(arguments: np.ndarray, folder: Path) -> np.ndarray:
    """(double, float) results of newlib on the emulated Cortex-M4F."""
    folder.mkdir(parents=True, exist_ok=True)
    for name in ("startup.c", "an386.ld"):
        shutil.copyfile(TARGET_FILES / name, folder / name)
    probe = Path(__file__).with_name("c") / "libm_probe.c"
    elf = folder / "probe.elf"
    link = ("-nostartfiles", "-T", str(folder / "an386.ld"), "--specs=rdimon.specs")
    subprocess.run(
        [tool("arm-none-eabi-gcc"), *CORTEX_M4, *link, str(folder / "startup.c"), str(probe), "-o", str(elf), "-lm"], check=True
    )
    np.ascontiguousarray(arguments, dtype="<f8").tofile(folder / "args.bin")
    subprocess.run(
        [tool("qemu-system-arm"), *QEMU, "-kernel", str(elf)],
        cwd=folder,
        check=True,
        stdin=subprocess.DEVNULL,
    )
    return np.fromfile(folder / "results.bin", dtype="<f8").reshape(-1, 2)


def glibc(arguments: np.ndarray) -> np.ndarray:
    """(double, float) results of the host's glibc."""
    libm = ctypes.CDLL("libm.so.6")
    single = {}
    for name in FUNCTIONS:
        function = getattr(libm, name + "f")
        function.restype = ctypes.c_float
        function.argtypes = [ctypes.c_float] * (2 if name == "pow" else 1)
        single[name] = function
    double = (math.exp, math.pow, math.sin, math.cos, math.tanh, math.log)
    out = np.empty((arguments.shape[0], 2))
    for k, (f, a, b) in enumerate(arguments):
        name = FUNCTIONS[int(f)]
        given = (a, b) if name == "pow" else (a,)
        out[k, 0] = double[int(f)](*given)
        out[k, 1] = single[name](*(np.float32(v) for v in given))
    return out


def exact(arguments: np.ndarray) -> np.ndarray:
    """[argument, precision, (rounded, remainder)]: mpmath's values at 120 bits of the double
    arguments and of the arguments rounded to float."""
    import mpmath

    mpmath.mp.prec = 120
    functions = (mpmath.exp, mpmath.power, mpmath.sin, mpmath.cos, mpmath.tanh, mpmath.log)
    out = np.empty((arguments.shape[0], 2, 2))
    for k, (f, a, b) in enumerate(arguments):
        for column, (x, y) in enumerate(((a, b), (float(np.float32(a)), float(np.float32(b))))):
            given = (mpmath.mpf(x), mpmath.mpf(y)) if int(f) == 1 else (mpmath.mpf(x),)
            out[k, column] = split(functions[int(f)](*given))
    return out


def ulps(values: np.ndarray, truth: np.ndarray, dtype: type) -> np.ndarray:
    """|values - truth| in units of the last place of `dtype` at truth; `truth` is the exact
    value as columns (rounded, remainder) so that errors below one ulp are seen too."""
    rounded, remainder = (truth[..., 0], truth[..., 1]) if truth.ndim == 2 else (truth, 0.0 * truth)
    spacing = np.spacing(np.abs(rounded).astype(dtype)).astype(np.float64)
    return np.abs((values - rounded) - remainder) / np.where(spacing > 0, spacing, np.finfo(dtype).smallest_subnormal)


def split(value: object) -> tuple[float, float]:
    """An mpmath number as (its double, the remainder as a double)."""
    rounded = float(value)  # type: ignore[arg-type]
    return rounded, float(value - rounded)  # type: ignore[operator]


def arguments_section(folder: Path) -> dict[str, float]:
    """Table 1; returns the share of arguments (over all functions) where newlib and glibc differ, per precision."""
    arguments = law_arguments(folder)
    host, target, truth = glibc(arguments), newlib(arguments, folder / "probe"), exact(arguments)
    print("1. The laws' arguments (distinct): newlib (Cortex-M4F) against glibc (host), error in ulp against mpmath")
    print(
        f"   {'function':<9}{'arguments':>10}  {'range':<24}{'differ d':>9}{'differ f':>9}  {'glibc d / f ulp':>16}  {'newlib d / f ulp':>17}"
    )
    differ = {"double": 0, "single": 0}
    for f, name in enumerate(FUNCTIONS):
        rows = arguments[:, 0] == f
        if not rows.any():
            continue
        a = arguments[rows, 1]
        shares = [float(np.mean(host[rows, j] != target[rows, j])) for j in (0, 1)]
        differ["double"] += int(np.sum(host[rows, 0] != target[rows, 0]))
        differ["single"] += int(np.sum(host[rows, 1] != target[rows, 1]))
        errors = [
            float(np.max(ulps(values[rows, j], truth[rows, j], dtype)))
            for values in (host, target)
            for j, dtype in ((0, np.float64), (1, np.float32))
        ]
        span = f"[{a.min():.3g}, {a.max():.3g}]"
        print(
            f"   {name:<9}{int(rows.sum()):>10}  {span:<24}{shares[0]:>9.2%}{shares[1]:>9.2%}  "
            f"{errors[0]:>7.2f} / {errors[1]:<6.2f}  {errors[2]:>8.2f} / {errors[3]:<6.2f}"
        )
        if name == "pow":
            print(f"   {'':<9}exponents: {', '.join(f'{e:.6g}' for e in np.unique(arguments[rows, 2]))}")
    total = arguments.shape[0]
    return {precision: count / total for precision, count in differ.items()}


# ---- 2. option (a): fotsm's own exp and log, as numba kernels ----
LN2_HI, LN2_LO, INV_LN2 = 6.93147180369123816490e-01, 1.90821492927058770002e-10, 1.44269504088896338700e00
EXP_P = (1.66666666666666019037e-01, -2.77777777770155933842e-03, 6.61375632143793436117e-05)
EXP_Q = (-1.65339022054652515390e-06, 4.13813679705723846039e-08)
LOG_EVEN = (3.999999999940941908e-01, 2.222219843214978396e-01, 1.531383769920937332e-01)
LOG_ODD = (6.666666666666735130e-01, 2.857142874366239149e-01, 1.818357216161805012e-01, 1.479819860511658591e-01)


#: 2^k for every normal k, so that scaling by 2^k is one exact multiplication.
POWERS_OF_TWO = np.array([math.ldexp(1.0, k) for k in range(-1022, 1024)])


@numba.njit(cache=True)
def own_exp(x: float) -> float:
    """e^x: x = k ln2 + r (ln2 in two parts, so r is exact), e^r = 1 + r + r c / (2 - c) with
    c = r - r^2 P(r^2) (fdlibm's minimax P), times 2^k from a table: + - * / only, no FMA.
    (Results below 2^-1022, subnormal, are left to the library in this prototype.)"""
    if math.isnan(x) or x > 709.782712893384:
        return x if math.isnan(x) else math.inf
    if x < -708.3964185322641:
        return math.exp(x)
    k = math.floor(x * INV_LN2 + 0.5)
    hi = x - k * LN2_HI
    lo = k * LN2_LO
    r = hi - lo
    t = r * r
    c = r - t * (EXP_P[0] + t * (EXP_P[1] + t * (EXP_P[2] + t * (EXP_Q[0] + t * EXP_Q[1]))))
    y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi)
    return y * POWERS_OF_TWO[int(k) + 1022]


@numba.njit(cache=True)
def own_log(x: float) -> float:
    """ln x for x > 0: x = 2^k (1 + f) with sqrt(2)/2 <= 1 + f < sqrt(2), s = f / (2 + f),
    ln(1 + f) = f - (f^2/2 - s (f^2/2 + R(s^2))) with fdlibm's minimax R: + - * / only."""
    if not x > 0.0 or x == math.inf:
        return math.nan if x < 0.0 or math.isnan(x) else (-math.inf if x == 0.0 else x)
    m, e = math.frexp(x)
    if m < 0.7071067811865476:
        m *= 2.0
        e -= 1
    f = m - 1.0
    s = f / (2.0 + f)
    z = s * s
    w = z * z
    r = z * (LOG_ODD[0] + w * (LOG_ODD[1] + w * (LOG_ODD[2] + w * LOG_ODD[3]))) + w * (
        LOG_EVEN[0] + w * (LOG_EVEN[1] + w * LOG_EVEN[2])
    )
    half_f2 = 0.5 * f * f
    return e * LN2_HI - ((half_f2 - (s * (half_f2 + r) + e * LN2_LO)) - f)


@numba.njit(cache=True)
def sum_of(values: np.ndarray, which: int) -> float:
    total = 0.0
    for v in values:
        if which == 0:
            total += np.exp(v)
        elif which == 1:
            total += own_exp(v)
        elif which == 2:
            total += np.log(v)
        else:
            total += own_log(v)
    return total


def prototype_section() -> None:
    import mpmath

    mpmath.mp.prec = 120
    generator = np.random.default_rng(3)
    ranges = {
        "exp": (generator.uniform(-40.0, 5.0, 20000), own_exp, mpmath.exp, np.exp),  # RBF features, e^-chi Ts
        "log": (np.exp(generator.uniform(-30.0, 5.0, 20000)), own_log, mpmath.log, np.log),  # |s|, |e| of sig^a
    }
    print("2. Option (a): fotsm's own exp and log as numba kernels, against mpmath and against np.exp, np.log")
    for name, (values, own, reference, library) in ranges.items():
        truth = np.array([split(reference(mpmath.mpf(v))) for v in values])
        own_values = np.array([own(v) for v in values])
        mine = float(np.max(ulps(own_values, truth, np.float64)))
        theirs = float(np.max(ulps(library(values), truth, np.float64)))
        differ = float(np.mean(own_values != library(values)))  # np.exp, np.log: glibc's in numba's code
        big = np.repeat(values, 50)
        base, ours = (0, 1) if name == "exp" else (2, 3)
        sum_of(big[:10], base), sum_of(big[:10], ours)
        timings = {}
        for which in (base, ours, base, ours):
            start = time.perf_counter()
            sum_of(big, which)
            timings.setdefault(which, []).append((time.perf_counter() - start) / big.size * 1e9)
        lib_ns, own_ns = min(timings[base]), min(timings[ours])
        print(
            f"   {name}: own max error {mine:.2f} ulp (library {theirs:.2f}), differs from the library at {differ:.1%} of "
            f"arguments; {own_ns:.2f} ns against {lib_ns:.2f} ns per call ({own_ns / lib_ns:.2f}x) in a numba loop"
        )


# ---- 3. option (b): the perturbation analysis ----
def perturbation_section(folder: Path, rates: dict[str, float], seeds: int, horizon: float) -> None:
    print(
        "3. Option (b): results moved by one ulp at the measured share of calls (double "
        f"{rates['double']:.1%}, single {rates['single']:.1%}), {seeds} seeds, T = {horizon:g} s, against the same C unmoved"
    )
    print(f"   {'run':<36}{'prec':<8}{'status':>7}{'t_conv d, samples':>19}{'band / unmoved':>22}{'u open loop':>14}")
    for label, run in experiments(horizon).items():
        Ts = run.controller.Ts
        for precision in ("double", "single"):
            c = traced_controller(c_files(run.controller, "law", precision), folder / f"{label}-{precision}".replace(" ", "_"))
            samples = list(trajectory_samples(run))
            c.lib.trace_restart(1, 0.0)
            unmoved = closed_loop(run, c)
            c.lib.trace_restart(1, 0.0)
            c.reset()
            plain = record(c, samples)
            scale = float(np.max(np.abs(np.array(plain.u))))
            same, shifts, bands, u_moves = 0, [], [], []
            for seed in range(1, seeds + 1):
                c.lib.trace_restart(seed, rates[precision])
                loop = closed_loop(run, c)
                same += (loop.stopped < 0) == (unmoved.stopped < 0)
                both_unreached = math.isinf(loop.t_conv) and math.isinf(unmoved.t_conv)
                shifts.append(0.0 if both_unreached else abs(loop.t_conv - unmoved.t_conv) / Ts)
                bands.append(loop.band / unmoved.band)
                c.lib.trace_restart(seed, rates[precision])
                c.reset()
                moved = record(c, samples)
                u_moves.append(float(np.max(np.abs(np.array(moved.u) - np.array(plain.u)))) / scale)
            print(
                f"   {label:<36}{precision:<8}{same:>4}/{seeds}{max(shifts):>19.0f}"
                f"{min(bands):>11.4f}-{max(bands):<10.4f}{max(u_moves):>14.2e}"
            )
        engine = engine_run(run)
        band, t_conv = loop_metrics(engine, run.controller)
        moved_x0 = engine_run(run.replace(x0=np.nextafter(np.asarray(run.x0, float), np.inf)))
        moved_band, moved_t_conv = loop_metrics(moved_x0, run.controller)
        shift = 0.0 if math.isinf(t_conv) and math.isinf(moved_t_conv) else abs(moved_t_conv - t_conv) / Ts
        print(f"   {'  yardstick: x0 one ulp away':<36}{'double':<8}{'':>7}{shift:>19.0f}{moved_band / band:>11.4f}")
    print("   PIL tolerance applied (fotsm.export.pil.TOLERANCES):")
    for precision, tolerance in TOLERANCES.items():
        print(
            f"     {precision}: u within {tolerance.u_share:g} of its largest value open loop, t_conv within "
            f"{tolerance.t_conv_samples} samples, band within a factor {tolerance.band_ratio:g}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--section", choices=("arguments", "prototype", "perturbation"), action="append")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--T", type=float, default=10.0, help="the horizon of the perturbed runs (s)")
    arguments = parser.parse_args()
    sections = arguments.section or ["arguments", "prototype", "perturbation"]
    with tempfile.TemporaryDirectory(prefix="fotsm-libm-") as scratch:
        folder = Path(scratch)
        rates = {"double": 0.1, "single": 0.1}
        if "arguments" in sections:
            rates = arguments_section(folder)
        if "prototype" in sections:
            prototype_section()
        if "perturbation" in sections:
            perturbation_section(folder, rates, arguments.seeds, arguments.T)


if __name__ == "__main__":
    main()

"""Write the workbook's notebooks (source of truth for their cells).

Run: python tools/make_notebooks.py [NAME ...], then python tools/golden.py [NAME ...] to execute them and keep
the outputs of the ``nbval-check-output`` cells only. Each notebook: a ``parameters`` cell of
literals (papermill), derived values in the next cell, figures and numbers in plain cells.
"""

from pathlib import Path

import nbformat as nbf

HERE = Path(__file__).resolve().parent.parent / "notebooks"

SETUP = """from pathlib import Path
import numpy as np
import pandas as pd
import matplotlib.pyplot as plt
import railbook as rb
from railbook import paper, plots

out = Path(output_dir)
out.mkdir(parents=True, exist_ok=True)"""


def md(text):
    return nbf.v4.new_markdown_cell(text.strip())


def code(text, *tags):
    c = nbf.v4.new_code_cell(text.strip())
    if tags:
        c.metadata["tags"] = list(tags)
    return c


def params(text):
    return code(text, "parameters")


def golden(text):
    return code(text, "nbval-check-output")


NOTEBOOKS = {}

NOTEBOOKS["table2"] = [
    md("""
# Table 2: eigenfrequencies of the vehicle models

The wheel stands on a rigid rail through the linearised Hertz spring k_H (Table 1 of the
paper). MODEL.md: the paper's car-body 0.36 Hz does not follow from Table 1's secondary
stiffness k_2 (about 0.92 Hz), but does from k_2 / 10. railbook keeps Table 1 and shows both.
"""),
    params('vehicle = "hs17t"\noutput_dir = "results"'),
    code(SETUP),
    code("""t2 = paper.table2(vehicle)
t2.to_csv(out / "table2.csv", index=False)
t2"""),
    md("""
**Why the numbers differ.** The half-axle and quarter-bogie frequencies agree with the
paper to the printed digits (closed forms). For the 1/8 vehicle, Table 1's k_2 = 0.45 kN/mm in
series with k_1 gives a car-body mode at 0.92 Hz and raises the bogie mode to 4.8 Hz; with
k_2 / 10 railbook finds 0.357 Hz, the paper's 0.36 Hz. The paper's Table 2 therefore used a
secondary stiffness ten times softer than its Table 1 prints (or repeated the uncoupled values).
"""),
    golden("""print(np.round(rb.vehicle_eigenfrequencies("eighth_vehicle", vehicle), 2))
print(np.round(rb.vehicle_eigenfrequencies("quarter_bogie", vehicle), 2))"""),
]

NOTEBOOKS["table3"] = [
    md("""
# Table 3: track modes, receptance curves, the three ballast topologies, Rheda's 230 Hz

Peaks of the direct receptance of the rail at the model centre (mid-span and above the centre
sleeper), for the default ballast topology (a), the two variants of MODEL.md, Rheda 2000 and
Aftrav. The figure (21) is not in the paper.
"""),
    params('fmin = 20.0\nfmax = 2000.0\nn_frequencies = 2000\nrheda_target_hz = 230.0\noutput_dir = "results"'),
    code(SETUP + "\nf = np.geomspace(fmin, fmax, n_frequencies)"),
    code("""t3 = paper.table3()
t3.to_csv(out / "table3.csv", index=False)
t3"""),
    code("""fig, axes = plots.new_axes(1, 2, figsize=(10, 3.6), sharey=True)
for name in ("ballast", "ballast_series", "ballast_zhai"):
    plots.receptance_curve(rb.receptance(name, f, "midspan"), ax=axes[0], name=name)
for name in ("rheda2000", "aftrav"):
    plots.receptance_curve(rb.receptance(name, f, "midspan"), ax=axes[1], name=name)
kp230 = paper.pad_stiffness_for("rheda2000", rheda_target_hz)
import dataclasses
stiff = dataclasses.replace(rb.load_track("rheda2000"), pad_stiffness=kp230)
plots.receptance_curve(rb.receptance(stiff, f, "midspan"), ax=axes[1],
                       name=f"rheda2000, k_p = {kp230 / 1e6:.0f} kN/mm", ls="--")
for ax, t in zip(axes, ("(a) ballast topologies", "(b) slab tracks")):
    ax.set_title(t)
    ax.legend(fontsize=7)
plots.save(fig, out, 21)
import xarray as xr
curves = xr.Dataset({n: rb.receptance(n, f, "midspan") for n in rb.list_tracks()})
rb.to_netcdf(xr.Dataset({k: np.abs(v).assign_attrs(units="m/N", long_name=f"|receptance| {k}") for k, v in curves.items()}),
             out / "receptance.nc");"""),
    md("""
**Paper vs railbook.** Ballast topology (a) gives 111 and 293 Hz at mid-span (paper: 110, 288).
The third peak is the pinned-pinned resonance: analytic 1067 Hz for a 0.60 m span (939 Hz for
0.65 m), which the receptance reproduces at mid-span (1069 Hz); above a sleeper the peak sits
at 1209 Hz, close to the paper's "1200 Hz". One value of 1200 Hz for both spacings cannot be the
pinned-pinned mode. Topology (b) (k_c in series) lowers the first mode to 75 Hz; topology (c)
(Zhai's ballast mass) adds one (51 and 135 Hz): neither matches Table 3, so (a) is the default.

For Rheda 2000 the rail-on-pad peak with Table 5's k_p = 40 kN/mm is at 165 Hz; the paper's
230 Hz needs k_p of about 79 kN/mm (computed above by root finding).
"""),
    golden("""print(np.round(rb.track_modes("ballast", "midspan")))
print(np.round(rb.track_modes("rheda2000", "midspan")))
print(round(paper.pinned_pinned_frequency("ballast")), round(paper.pinned_pinned_frequency("rheda2000")))
print(round(kp230 / 1e6))"""),
]

NOTEBOOKS["irregularity"] = [
    md("""
# Figs. 7 and 8: random track irregularities and the PSD check

Claus & Schiehlen PSD (eq. 6), band-limited synthesis as MODEL.md reads eqs. 10-15. The
paper's D1 (3-25 m) and D2 (0.05-3 m) bands are its own naming; EN 13848-5's D2 is 25-70 m.
"""),
    params('seed = 1\nlength = 100.0\nlong_length = 2000.0\npsd = "claus_schiehlen"\noutput_dir = "results"'),
    code(SETUP + "\nr1 = rb.irregularity('D1', seed=seed, length=length, psd=psd)\nr2 = rb.irregularity('D2', seed=seed, length=length, psd=psd)"),
    code("""fig, axes = plots.new_axes(2, 1, figsize=(7, 4.5), sharex=True)
plots.profile_plot(r1, ax=axes[0], name="D1 (3-25 m)")
plots.profile_plot(r2, ax=axes[1], name="D2 (0.05-3 m)", color="C1")
for ax in axes:
    ax.legend(fontsize=7)
plots.save(fig, out, 7)
import xarray as xr
for band, r in (("D1", r1), ("D2", r2)):
    rb.to_netcdf(r.to_dataset(), out / f"irregularity_{band}.nc");"""),
    code("""from railbook.irregularity import get_psd
p = get_psd(psd)
fig, axes = plots.new_axes(1, 2, figsize=(10, 3.6))
for ax, band in zip(axes, ("D1", "D2")):
    L = long_length if band == "D1" else 300.0
    r = rb.irregularity(band, seed=seed, length=L, psd=psd)
    est = rb.profile_psd(r, psd=psd, segment_length=L / 16)
    lim = (3.0, 25.0) if band == "D1" else (0.05, 3.0)
    plots.psd_check(est, p, ax=ax, name=band, band=lim)
    ax.set_title(band)
plots.save(fig, out, 8);"""),
    code("""rows = []
for band in ("D1", "D2"):
    r = rb.irregularity(band, seed=seed, length=long_length if band == "D1" else 300.0, psd=psd)
    rows.append({"band": band, "rms_analytic_mm": rb.band_rms(band, psd) * 1e3,
                 "rms_realisation_mm": float(r.std()) * 1e3,
                 "rms_in_100m_mm": float(rb.irregularity(band, seed=seed, psd=psd).std()) * 1e3})
rms = pd.DataFrame(rows)
rms.to_csv(out / "irregularity_rms.csv", index=False)
rms"""),
    md("""
**The paper's eq. 11.** Read as printed, the frequencies start at Omega = 0 and eqs. 12-14 add
Phi(0) terms: the long-wavelength content outside the band then dominates and the RMS is about
6.6 mm, against "1 to 1.5 mm" in the text. railbook puts the N frequencies at the mid-points
of N equal intervals of the band (MODEL.md), which gives 1.18 mm in D1 and 0.115 mm in D2:
"""),
    code("""import math
def rms_as_printed(band, N=200):
    lmin, lmax = {"D1": (3, 25), "D2": (0.05, 3)}[band]
    wmax, wmin = 2 * math.pi / lmin, 2 * math.pi / lmax
    dw = (wmax - wmin) / N
    wn = np.arange(N) * dw
    A2 = p(wn) * dw / (2 * math.pi)
    A2[0] = 0.0
    A2[1] = (p(dw) / (2 * math.pi) + 4 / (12 * math.pi) * p(0.0)) * dw
    A2[2] = (p(2 * dw) / (2 * math.pi) + 1 / (12 * math.pi) * p(0.0)) * dw
    return math.sqrt(A2.sum())
print(f"eq. 11 as printed, D1: {rms_as_printed('D1') * 1e3:.1f} mm")"""),
    golden("""print(round(rb.band_rms("D1") * 1e3, 3), round(rb.band_rms("D2") * 1e3, 4))
print(round(rb.band_rms("D1", "german_low") * 1e3, 3))"""),
]

NOTEBOOKS["fig02"] = [
    md("""
# Fig. 2: Hertz nonlinear and linearised contact

Rail deflection at the model centre while the vehicle passes, for the two contact laws
(F = C_H delta^1.5 with C_H = 1.04e11 N/m^1.5, MODEL.md; F = k_H delta with k_H = 1460 kN/mm).
"""),
    params('track = "ballast"\nmodel = "quarter_bogie"\nspeed = 360.0\nprofile = "D1"\nseed = 1\noutput_dir = "results"'),
    code(SETUP),
    code("""runs = {c: rb.simulate(track=track, model=model, speed=speed, profile=profile, seed=seed, contact=c)
        for c in ("hertz", "linear")}
fig, ax = plots.new_axes()
for c, ds in runs.items():
    x = ds.x_wheel.isel(wheel=0)
    ax.plot(x, ds.rail_deflection * 1e3, label=f"{c} contact")
ax.set_xlim(-5, 5)
ax.set_xlabel("wheel position from the model centre [m]")
ax.set_ylabel("rail deflection at the centre [mm]")
ax.legend()
plots.save(fig, out, 2)
for c, ds in runs.items():
    rb.to_netcdf(ds, out / f"fig02_{c}.nc")"""),
    code("""pd.DataFrame({c: rb.daf(ds)[["daf_contact", "daf_pad", "daf_primary"]].to_pandas() for c, ds in runs.items()})"""),
    md("The two laws agree closely, as in the paper: the linearised stiffness is the tangent of Hertz's law at about the static wheel load."),
    golden("""for c, ds in runs.items():
    print(c, round(float(ds.rail_deflection.max()) * 1e3, 3), round(float(rb.daf(ds).daf_contact), 3))"""),
]

NOTEBOOKS["fig04_fig05"] = [
    md("""
# Figs. 4 and 5: vehicle models, one axle and two

Fig. 4: rail deflection at the model centre under the half-axle, quarter-bogie and 1/8-vehicle
models. Fig. 5: one quarter-bogie axle against two uncoupled ones 2.5 m apart (model "bogie").
"""),
    params('track = "ballast"\nspeed = 360.0\nprofile = "D1"\nseed = 1\noutput_dir = "results"'),
    code(SETUP),
    code("""runs = {m: rb.simulate(track=track, model=m, speed=speed, profile=profile, seed=seed)
        for m in ("half_axle", "quarter_bogie", "eighth_vehicle", "bogie")}
fig, ax = plots.new_axes()
for m in ("half_axle", "quarter_bogie", "eighth_vehicle"):
    ds = runs[m]
    ax.plot(ds.x_wheel.isel(wheel=0), ds.rail_deflection * 1e3, label=m)
ax.set_xlim(-6, 6)
ax.set_xlabel("wheel position from the model centre [m]")
ax.set_ylabel("rail deflection at the centre [mm]")
ax.legend()
plots.save(fig, out, 4)
fig, ax = plots.new_axes()
for m in ("quarter_bogie", "bogie"):
    ds = runs[m]
    ax.plot(ds.time, ds.rail_deflection * 1e3, label={"quarter_bogie": "one axle", "bogie": "two axles (2.5 m)"}[m])
ax.set_xlabel("time [s]")
ax.set_ylabel("rail deflection at the centre [mm]")
ax.set_xlim(0.35, 0.45)
ax.legend()
plots.save(fig, out, 5)
for m, ds in runs.items():
    rb.to_netcdf(ds, out / f"fig04_{m}.nc");"""),
    code("""pd.DataFrame({m: rb.daf(ds)[["daf_contact", "daf_pad", "daf_primary"]].to_pandas() for m, ds in runs.items()}).T"""),
    md("""The half axle (one mass on k_H carrying (m_b + m_c) g as a constant force) has a single
mode at 221 Hz; the quarter bogie and 1/8 vehicle give nearly the same rail response, which is
why the paper (and railbook's default) uses the quarter bogie. With two axles 2.5 m apart the
rail deflection under each axle is nearly that of one axle: the axles interact little."""),
    md("""**The paper's frequency argument** (section 2.1): the half axle's single mode (220.9 Hz)
lies next to Rheda's 230 Hz mode and the sleeper-passing frequency at 360 km/h (166.66 Hz with
0.60 m). railbook's values for the same three:"""),
    code("""spacing = rb.load_track(track).sleeper_spacing
pd.DataFrame({"paper_hz": [220.9, 230.0, 166.66],
              "railbook_hz": [rb.vehicle_eigenfrequencies("half_axle")[0],
                              rb.track_modes("rheda2000", "midspan")[1], speed / 3.6 / spacing]},
             index=["half-axle mode", "Rheda rail-on-pad mode", f"sleeper passing at {speed:g} km/h"]).round(1)"""),
    golden("""for m, ds in runs.items():
    print(m, round(float(ds.rail_deflection.max()) * 1e3, 3))"""),
]

NOTEBOOKS["fig15_fig16"] = [
    md("""
# Figs. 15 and 16: contact force on ballast at 360 km/h, pad forces on Rheda at 300 km/h

Same rail (seed) for every track and speed. The paper quotes DAFs of 1.337 ("D11") and 1.398
("D21") for Fig. 15.
"""),
    params('seed = 1\nspeed_fig15 = 360.0\nspeed_fig16 = 300.0\nmodel = "quarter_bogie"\noutput_dir = "results"'),
    code(SETUP + "\ntext = paper.paper_table('text_values')"),
    code("""fig, axes = plots.new_axes(2, 1, figsize=(7, 5), sharex=True)
runs15 = {}
for ax, prof, color in zip(axes, ("D1", "D2"), ("C0", "C1")):
    ds = rb.simulate(track="ballast", model=model, speed=speed_fig15, profile=prof, seed=seed)
    runs15[prof] = ds
    plots.time_history(ds, ax=ax, color=color, label_text=f"{prof}, seed {seed}")
    ax.axhline(ds.attrs["static_contact_force"] / 1e3, color="k", ls="--", lw=0.8, label="static")
    ax.set_xlim(-30, 30)
    ax.legend(fontsize=7)
plots.save(fig, out, 15)
pd.DataFrame({p: rb.daf(ds)[["daf_contact", "max_contact_force", "contact_loss_time"]].to_pandas()
              for p, ds in runs15.items()})"""),
    code("""fig, axes = plots.new_axes(2, 1, figsize=(7, 5), sharex=True)
runs16 = {}
for ax, prof in zip(axes, ("D1", "D2")):
    ds = rb.simulate(track="rheda2000", model=model, speed=speed_fig16, profile=prof, seed=seed)
    runs16[prof] = ds
    x = ds.x_wheel.isel(wheel=0)
    for p in ds["pad"].values:
        ax.plot(x, ds.pad_force.sel(pad=p) / 1e3, lw=0.6, color=plt.cm.viridis((p + 6) / 12))
    ax.axhline(ds.attrs["static_pad_force"] / 1e3, color="k", ls="--", lw=0.8, label="static (central pad)")
    ax.set_ylabel("railpad force [kN]")
    ax.set_title(f"Rheda 2000, {prof}, {speed_fig16:g} km/h: the 13 monitored pads", fontsize=8)
    ax.legend(fontsize=7)
axes[-1].set_xlabel("wheel position from the model centre [m]")
axes[-1].set_xlim(-6, 6)
plots.save(fig, out, 16)
for p, ds in runs15.items():
    rb.to_netcdf(ds, out / f"fig15_{p}.nc")
for p, ds in runs16.items():
    rb.to_netcdf(ds, out / f"fig16_{p}.nc");"""),
    md("""
**Paper vs railbook.** railbook's D1 DAF at 360 km/h on ballast is about 1.2 for this rail; the
paper's 1.337 belongs to its own (unpublished) realisation: a single realisation of a random
profile is not reproducible, which is why the Table 7 notebook shows the spread over
realisations. The paper's "D21" 1.398 cannot be the D2 band of Table 7 (2.80 for ballast), and
railbook's D2 run loses contact briefly (see `contact_loss_time`).
"""),
    golden("""for p, ds in runs15.items():
    print(p, round(float(rb.daf(ds).daf_contact), 3))
for p, ds in runs16.items():
    print(p, round(float(rb.daf(ds).daf_pad), 3))"""),
]

NOTEBOOKS["table7"] = [
    md("""
# Table 7 and Figs. 17-20: dynamic amplification against speed

A sweep over the three tracks, both profiles, 200-360 km/h and several realisations (the same
seed is the same rail on every track and at every speed). The paper's Table 7 is one
realisation; railbook gives realisation 1 (`contact_D1` ...) and the spread over all of them
(mean, min, max), since one realisation is not a design value.
"""),
    params('tracks = ["ballast", "rheda2000", "aftrav"]\nprofiles = ["D1", "D2"]\nspeed_min = 200.0\nspeed_max = 360.0\nspeed_step = 20.0\nseeds = [1, 2, 3, 4, 5]\nmodel = "quarter_bogie"\ncache_dir = ""\noutput_dir = "results"'),
    code(SETUP + """
speeds = np.arange(speed_min, speed_max + 0.5 * speed_step, speed_step)
cache = cache_dir or None"""),
    code("""sw = rb.sweep(tracks=tracks, profiles=profiles, speeds=speeds, seeds=seeds, model=model, cache=cache)
rb.to_netcdf(sw, out / "sweep_table7.nc")
sw"""),
    code("""ref = paper.paper_table("table7").set_index("track")
peak = sw[["daf_contact", "daf_pad"]].max("speed")
rows = []
for t in sw.track.values:
    row = {"track": t}
    for var, col in (("daf_contact", "contact"), ("daf_pad", "pads")):
        for prof in sw.profile.values:
            v = peak[var].sel(track=t, profile=prof)
            row[f"{col}_{prof}"] = round(float(v.isel(realization=0)), 3)
            row[f"{col}_{prof}_mean"] = round(float(v.mean()), 3)
            row[f"{col}_{prof}_min"] = round(float(v.min()), 3)
            row[f"{col}_{prof}_max"] = round(float(v.max()), 3)
            if t in ref.index and f"{col}_{prof}" in ref.columns:
                row[f"paper_{col}_{prof}"] = ref.loc[t, f"{col}_{prof}"]
    rows.append(row)
t7 = pd.DataFrame(rows)
t7.to_csv(out / "table7.csv", index=False)
cols = ["track"] + [c for c in t7.columns if c.startswith(("contact_", "pads_", "paper_")) and not c.endswith(("_min", "_max"))]
t7[cols]"""),
    code("""def envelope(var, number, tracks_, profile="D1", ylabel=None, scale=1.0):
    fig, axes = plots.new_axes(1, len(tracks_), figsize=(5 * len(tracks_), 3.6), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, t, letter in zip(axes, tracks_, "abc"):
        if t not in sw.track.values:
            continue
        col = {"daf_contact": "contact", "daf_pad": "pads"}.get(var)
        pv = ref.loc[t, f"{col}_{profile}"] if col and t in ref.index else None
        s = sw if scale == 1.0 else sw.assign({var: sw[var] * scale})
        plots.daf_envelope(s, var, t, profile, ax=ax, paper=pv)
        ax.set_title(f"({letter}) {t}, {profile}" if len(tracks_) > 1 else f"{t}, {profile}")
        if ylabel:
            ax.set_ylabel(ylabel)
    plots.save(fig, out, number)
    return fig

envelope("daf_contact", 17, ["ballast", "rheda2000"])
envelope("daf_pad", 18, ["ballast", "rheda2000"])
envelope("max_primary_suspension_force", 19, ["ballast"], ylabel="max primary suspension force [kN]", scale=1e-3)
envelope("daf_primary", 20, ["rheda2000"]);"""),
    code("""text = paper.paper_table("text_values")
spd = pd.DataFrame({
    "speed_of_max_daf_contact (mean DAF)": sw.daf_contact.mean("realization").idxmax("speed").to_pandas().stack(),
    "speed_of_max_primary_force (mean)": sw.max_primary_suspension_force.mean("realization").idxmax("speed").to_pandas().stack(),
    "speed_of_max_daf_primary (mean)": sw.daf_primary.mean("realization").idxmax("speed").to_pandas().stack(),
})
spd"""),
    md("""
**Speed of the maximum.** The paper finds the largest primary-suspension force at 320 km/h
(ballast, Fig. 19) and the largest primary DAF at 280 km/h (Rheda, Fig. 20). railbook's
primary forces fall with speed over 200-360 km/h. The bogie mode (3.82 Hz on the primary
suspension) is excited by the wavelength v / 3.82 Hz, which is 14.5 m at 200 km/h but leaves
the D1 band (longest 25 m) above v = 25 m x 3.82 Hz = 344 km/h. What is left at high speed is
the wheel-on-track response, which the primary suspension filters. The contact DAF, driven by
the short wavelengths of the band, rises with speed as in the paper (maximum at 360 km/h).
"""),
    md("""
**Paper vs railbook.** Both find that the D1 (3-25 m) amplification is similar on all three
tracks and that the very short wavelengths of D2 separate them, ballast being far worse than
the slab tracks. railbook's D1 factors are lower than the paper's 1.32-1.33: a single random
realisation of a band with few wavelengths in 60 m varies a lot (see the min-max columns),
and the paper's model details (mesh, time step, contact interpolation, damping of the slab
platform, assumed here per MODEL.md) are not published. In D2 railbook's ballast factor is
below the paper's 2.80; the Rheda and Aftrav factors come close to the paper's. The pad
factors follow the same pattern.
"""),
    golden("""print(t7[["track", "contact_D1", "contact_D2", "pads_D1", "pads_D2"]].round(2).to_string(index=False))"""),
]

NOTEBOOKS["validation"] = [
    md("""
# Validation: convergence, frequency-domain and moving-load references

1. Convergence of the maximum contact force (D2, 360 km/h) with time step and element length
   (MODEL.md: halving either must change it by less than 1 %).
2. A wheel standing on the track under a harmonic irregularity against
   r / |alpha_wheel + 1/k_H + alpha_rail| from railbook's own receptances.
3. A constant load moving over a densely supported rail against the steady-state solution of
   a Timoshenko beam on a viscoelastic (Winkler) bed.
"""),
    params('track = "ballast"\nspeed = 360.0\nseed = 1\noutput_dir = "results"'),
    code(SETUP + "\nimport railbook.passage as P"),
    code("""dts = [1e-4, 5e-5, 2.5e-5]
epbs = [2, 4, 8]
P.STEPS_PER_PERIOD = 2  # the study tries steps coarser than the default check allows
grid = {(e, dt): float(rb.daf(rb.simulate(track=track, profile="D2", speed=speed, seed=seed, dt=dt,
                                          elements_per_bay=e)).max_contact_force)
        for e in epbs for dt in dts}
P.STEPS_PER_PERIOD = 10
base = grid[P.ELEMENTS_PER_BAY, P.DT]
conv = pd.DataFrame({f"dt = {dt * 1e6:g} us": [100 * (grid[e, dt] / base - 1) for e in epbs] for dt in dts},
                    index=[f"{e} elements/bay" for e in epbs])
conv.to_csv(out / "convergence.csv")
fig, ax = plots.new_axes()
for e in epbs:
    ax.semilogx(dts, [grid[e, dt] / 1e3 for dt in dts], "o-", label=f"{e} elements per bay")
ax.axhspan(0.99 * base / 1e3, 1.01 * base / 1e3, color="0.85", zorder=0, label="default +- 1 %")
ax.set_xlabel("time step [s]")
ax.set_ylabel("max contact force, D2 [kN]")
ax.legend()
plots.save(fig, out, 23)
conv.round(2)"""),
    code("""from railbook.validation import standing_wheel_check, timoshenko_winkler_deflection
rows = []
for f in (30.0, 60.0, 110.0, 200.0, 300.0, 500.0, 800.0):
    res = standing_wheel_check(f, track=track, model="quarter_bogie")
    rows.append({"frequency_hz": f, "time_domain_N": res["time_domain"], "frequency_domain_N": res["frequency_domain"]})
harm = pd.DataFrame(rows)
harm["difference_pct"] = 100 * (harm.time_domain_N / harm.frequency_domain_N - 1)
r0 = 2e-6
fig, ax = plots.new_axes()
ax.loglog(harm.frequency_hz, harm.frequency_domain_N / r0 / 1e6, "k-", label="frequency domain")
ax.loglog(harm.frequency_hz, harm.time_domain_N / r0 / 1e6, "o", label="time domain (Newmark)")
ax.set_xlabel("frequency [Hz]")
ax.set_ylabel("contact force per irregularity [N/um]")
ax.legend()
plots.save(fig, out, 24)
harm.round(4)"""),
    code("""import dataclasses
k, s, c = 1e6, 0.1, 200.0
wink = dataclasses.replace(rb.load_track("ballast"), name="winkler", sleeper_spacing=s, pad_stiffness=1e13,
                           pad_damping=0.0, sleeper_mass=1e-3, ballast_stiffness=k * s, ballast_damping=c)
rows = []
for v_kmh in (100.0, 300.0, 500.0):
    ds = rb.simulate(track=wink, model="half_axle", speed=v_kmh, profile="smooth")
    i = int(np.argmin(np.abs(ds.x_wheel.values[0])))
    F = float(ds.contact_force[0, i])
    rows.append({"speed_kmh": v_kmh, "railbook_mm": float(ds.rail_deflection[i]) * 1e3,
                 "analytic_mm": timoshenko_winkler_deflection(wink.rail, k, F, v_kmh / 3.6, c / s) * 1e3,
                 "static_mm": timoshenko_winkler_deflection(wink.rail, k, F) * 1e3})
mov = pd.DataFrame(rows)
mov["difference_pct"] = 100 * (mov.railbook_mm / mov.analytic_mm - 1)
fig, ax = plots.new_axes()
ax.plot(mov.speed_kmh, mov.analytic_mm, "k-", label="Timoshenko beam on a viscoelastic bed")
ax.plot(mov.speed_kmh, mov.railbook_mm, "o", label="railbook")
ax.set_xlabel("train speed [km/h]")
ax.set_ylabel("deflection under the load [mm]")
ax.legend()
plots.save(fig, out, 25)
harm.to_csv(out / "harmonic_check.csv", index=False)
mov.to_csv(out / "moving_load_check.csv", index=False)
mov.round(4)"""),
    golden("""print(bool(conv.abs().loc[["2 elements/bay", "4 elements/bay"], ["dt = 50 us", "dt = 25 us"]].max().max() < 1.0))
print(bool(harm.difference_pct.abs().max() < 1.0), bool(mov.difference_pct.abs().max() < 1.0))"""),
]

NOTEBOOKS["explorer"] = [
    md("""
# Explorer: one passage on the sliders

Track (bundled or your own TOML file), vehicle model, speed, profile band and seed, contact
law and pad stiffness; the contact force, the 13 pad forces and the DAFs of one passage
(about a quarter of a second on ballast; repeated settings come from a cache), and DAF against
speed with the button. The logic lives in `railbook/widgets.py`.
"""),
    params('interactive = True\ntrack = "ballast"\nspeed = 360.0\nprofile = "D1"\noutput_dir = "results"'),
    code("""from pathlib import Path
import railbook as rb
from railbook.widgets import Explorer
out = Path(output_dir)
out.mkdir(parents=True, exist_ok=True)
ex = Explorer(track=track, speed=speed, profile=profile)"""),
    code("""if interactive:
    display(ex)"""),
    code("""ex.update()
sweep = ex.sweep_speeds([250.0, 300.0, 350.0])
ex.fig.savefig(out / "fig26.png", bbox_inches="tight")
sweep.to_dataframe()"""),
    golden("""print(round(float(ex.daf.daf_contact), 3), round(float(sweep.daf_contact.max()), 3))"""),
]


def main(names=()):
    for name, cells in NOTEBOOKS.items():
        if names and name not in names:
            continue
        nb = nbf.v4.new_notebook()
        nb.cells = cells
        for i, c in enumerate(nb.cells):  # stable ids: regenerating gives clean diffs
            c["id"] = f"{name}-{i:02d}"
        nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
        nb.metadata["language_info"] = {"name": "python"}
        nbf.write(nb, HERE / f"{name}.ipynb")
        print("wrote", HERE / f"{name}.ipynb")


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])

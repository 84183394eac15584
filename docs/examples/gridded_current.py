"""Plan a leg in an ocean-model current read from NetCDF files (CF conventions).

Usage: python gridded_current.py [OUTPUT_FOLDER]   (default: ./armpa-examples/gridded_current)

Writes a synthetic forecast/truth pair as CF NetCDF files (a tidal ellipse and an
eddy around an island whose cells are NaN; the truth adds a smooth error), reads
them back with ``open_current``, plans a leg past the island with DE, IPOPT and
the hybrid in the truth, and then plans the same leg on the forecast and flies
it in the truth. Prints the times and writes three figures: the field, the leg,
and forecast against truth.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from armpa_opt import solve_leg  # noqa: E402
from armpa_opt.motion.kinematics import march  # noqa: E402
from armpa_opt.motion.plot import save_leg_figure  # noqa: E402
from armpa_opt.motion.problem import make_leg_problem  # noqa: E402
from armpa_opt.world.gridded import open_current, synthetic_pair  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else "armpa-examples/gridded_current")
out.mkdir(parents=True, exist_ok=True)

# 10 x 10 km, 3 depths, half-hourly steps over 4 h; the files are what a user downloads
forecast_ds, truth_ds = synthetic_pair((0.0, 10_000.0, 0.0, 10_000.0), depths=(0.0, 50.0, 100.0),
                                       times=tuple(range(0, 14_401, 1800)), seed=4, n=30)
forecast_ds.to_netcdf(out / "forecast.nc")
truth_ds.to_netcdf(out / "truth.nc")
truth, forecast = open_current(out / "truth.nc"), open_current(out / "forecast.nc")
print(f"truth: {truth.source}")
print(f"  {truth.x.size} x {truth.y.size} nodes, depths {list(truth.z)} m, "
      f"times {truth.time_range[0]:g}..{truth.time_range[1]:g} s, "
      f"land cells {int(truth.land_columns.sum())}")


def field_panel(ax, field, t, z=20.0, title=""):
    """Speed (colour), direction (arrows) and land (grey) of ``field`` at time t, depth z."""
    xs, ys = np.linspace(*field.extent[:2], 60), np.linspace(*field.extent[2:], 60)
    gx, gy = np.meshgrid(xs, ys)
    pts = np.stack([gx, gy, np.full_like(gx, z)], -1)
    vel = field.velocity(pts, t)
    speed = np.hypot(vel[..., 0], vel[..., 1])
    im = ax.pcolormesh(gx / 1e3, gy / 1e3, speed, shading="auto", cmap="viridis")
    land = field.land_at(pts[..., :2])
    ax.contourf(gx / 1e3, gy / 1e3, land.astype(float), levels=[0.5, 1.5], colors=["0.6"])
    s = slice(None, None, 5)
    ax.quiver(gx[s, s] / 1e3, gy[s, s] / 1e3, vel[s, s, 0], vel[s, s, 1], color="w",
              scale=12, width=0.004)
    ax.set_aspect("equal")
    ax.set_xlabel("x east (km)")
    ax.set_ylabel("y north (km)")
    ax.set_title(title)
    return im


# 1. the field
fig, axes = plt.subplots(1, 2, figsize=(11, 4.8), layout="constrained")
for ax, t in zip(axes, (0.0, 10_800.0), strict=True):
    im = field_panel(ax, truth, t, title=f"truth at t = {t / 3600:g} h, depth 20 m")
fig.colorbar(im, ax=axes, label="speed (m/s)")
fig.savefig(out / "field.png", dpi=110)
plt.close(fig)

# 2. a leg past the island, planned in the truth
start, goal, t0 = (1500.0, 4800.0, 20.0), (8200.0, 5200.0, 40.0), 600.0
problem = make_leg_problem(start, goal, current=truth, t0=t0, name="leg past the island")
print(f"leg of {problem.distance:.0f} m from t = {t0:g} s; "
      f"still water: {problem.distance / problem.speed:.0f} s")
results = {name: solve_leg(problem, solver=name, seed=0)
           for name in ("de", "nlp-ipopt", "hybrid")}
for name, r in results.items():
    m = r.metrics
    print(f"{name:9s} {r.status.value:9s} T = {m['path_time']:7.1f} s  L = {m['length']:5.0f} m"
          f"  collision-free = {m['collision_free']}  CPU = {r.stats.cpu_time:.2f} s")
save_leg_figure(problem, results, out / "leg.png", title="a leg through a gridded current")

# 3. forecast against truth: the same leg planned on the forecast, flown in the truth
on_forecast = make_leg_problem(start, goal, current=forecast, t0=t0)
plan = solve_leg(on_forecast, solver="hybrid", seed=0)
flown = march(plan.solution.points, truth, t0, problem.speed).duration[0]
best = results["hybrid"].metrics["path_time"]
print(f"planned on the forecast: {plan.metrics['path_time']:.1f} s as forecast, "
      f"{flown:.1f} s flown in the truth ({100 * (flown - best) / best:+.2f} % against the "
      f"path planned in the truth)")
fig, axes = plt.subplots(1, 2, figsize=(11, 4.8), layout="constrained")
im = field_panel(axes[0], forecast, t0, title=f"forecast at t = {t0:g} s, depth 20 m")
fig.colorbar(im, ax=axes[0], label="speed (m/s)")
xs, ys = np.linspace(*truth.extent[:2], 60), np.linspace(*truth.extent[2:], 60)
gx, gy = np.meshgrid(xs, ys)
pts = np.stack([gx, gy, np.full_like(gx, 20.0)], -1)
err = truth.velocity(pts, t0) - forecast.velocity(pts, t0)
im2 = axes[1].pcolormesh(gx / 1e3, gy / 1e3, np.hypot(err[..., 0], err[..., 1]),
                         shading="auto", cmap="magma")
fig.colorbar(im2, ax=axes[1], label="|truth − forecast| (m/s)")
for ax in axes:
    ax.plot(plan.solution.points[:, 0] / 1e3, plan.solution.points[:, 1] / 1e3, "r-",
            lw=1.8, label="planned on the forecast")
    ax.plot(results["hybrid"].solution.points[:, 0] / 1e3,
            results["hybrid"].solution.points[:, 1] / 1e3, "w--", lw=1.5,
            label="planned in the truth")
axes[1].set_aspect("equal")
axes[1].set_title("forecast error and the two paths")
axes[1].set_xlabel("x east (km)")
axes[0].legend(loc="lower left", fontsize=8)
fig.savefig(out / "forecast_vs_truth.png", dpi=110)
plt.close(fig)
for name in ("field.png", "leg.png", "forecast_vs_truth.png"):
    print(f"wrote {out / name}")

"""The figures of examples/mujoco/hop.py: mujoco_hop.png (body height, rod, rod force, the
chamber pressures and Rp, against the monopod FMU's run where there is one) and
mujoco_hop_energy.png (the energy split)."""

import numpy as np


def plot(r, ref, energy, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    t = r["time"]
    fig, ax = plt.subplots(5, 1, figsize=(9, 11), sharex=True)
    ax[0].plot(t, r["body.height"] * 100, color="tab:red", label="MuJoCo")
    ax[1].plot(t, r["rod.position"] * 1000, color="tab:red")
    ax[2].plot(t, r["rod.force"], color="tab:red", label="rod.force")
    ax[2].plot(t, r["contact.force"], color="tab:green", lw=0.8, label="ground (MuJoCo contact)")
    ax[3].plot(t, r["cylinder.p_a"] / 1e5, color="tab:red", label="p_A")
    ax[3].plot(t, r["cylinder.p_b"] / 1e5, color="tab:purple", label="p_B")
    ax[4].plot(t, r["accumulator.pressure"] / 1e5, color="tab:red", label="MuJoCo")
    ax[4].fill_between(t, 0, 1, where=r["storage.active"] > 0.5, color="tab:red", alpha=0.12,
                       transform=ax[4].get_xaxis_transform(), label="storage.active")
    if ref is not None:
        style = dict(color="tab:gray", ls="--", lw=1)
        ax[0].plot(ref["time"], ref["body.height"] * 100, label="monopod FMU", **style)
        ax[1].plot(ref["time"], ref["rod.position"] * 1000, **style)
        ax[4].plot(ref["time"], ref["accumulator.pressure"] / 1e5, label="monopod FMU", **style)
    finish(fig, ax, ["body height [cm]", "rod position Y [mm]", "force [N]", "chamber pressure [bar]",
                     "Rp pressure [bar]"],
           "Hopping monopod in MuJoCo, the IEHA FMU (monopod_leg, kinematic) coupled at 1 ms: storage strategy",
           out / "mujoco_hop.png")
    plot_energy(r, energy, out)


def finish(fig, ax, labels, title, path):
    """Labels, grids and legends (all panels but the second), the title, and the file."""
    import matplotlib.pyplot as plt

    for a, label in zip(ax, labels):
        a.set_ylabel(label)
        a.grid(alpha=0.3)
    for a in (ax[0], *ax[2:]):
        a.legend(loc="upper right", fontsize=8)
    ax[-1].set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def plot_energy(r, energy, out):
    import matplotlib.pyplot as plt

    t = r["time"]
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for key, label, color in [("energy.shaft", "shaft", "black"), ("energy.hydraulic", "hydraulic (into the cylinder)",
                                                                  "tab:blue"),
                              ("work.joint", "work on MuJoCo's rod joint", "tab:red"),
                              ("energy.dissipated", "dissipated (FMU)", "tab:orange")]:
        ax.plot(t, r[key] - r[key][0], color=color, label=label)
    ax.plot(t, energy["stored_series"], color="tab:green", label="stored (Rp gas + oil)")
    ax.plot(t, energy["residual_series"], color="tab:gray", ls=":", label="shaft - (joint + dissipated + stored)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("energy since the start [J]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"Energy split; residual {energy['residual']:.3f} J, tolerance {energy['tolerance']:.3f} J")
    fig.tight_layout()
    fig.savefig(out / "mujoco_hop_energy.png", dpi=80)
    plt.close(fig)
    return np.asarray(energy["residual_series"])


def animate(r, model, path, joints=None, fps=25, size=(300, 240)):
    """A GIF of the run as MuJoCo's offscreen renderer draws it from the model's side camera
    (MUJOCO_GL=egl where there is no display), at `fps` frames per simulated second.
    `joints`: joint name -> the record's key of its position (default the monopod's)."""
    import mujoco
    from PIL import Image

    joints = joints or {"body_z": "body.height", "rod": "rod.position", "spring": "spring.compression"}
    data = mujoco.MjData(model)
    frames = []
    with mujoco.Renderer(model, size[0], size[1]) as renderer:
        for t in np.arange(0.0, r["time"][-1], 1.0 / fps):
            i = int(np.searchsorted(r["time"], t))
            for name, key in joints.items():
                data.qpos[model.joint(name).qposadr[0]] = r[key][i]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera="side")
            frames.append(Image.fromarray(renderer.render()).quantize(colors=64))
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0, optimize=True)
    return len(frames)


def plot_knee(r, ref, out):
    """mujoco_knee.png: knee angle (wanted, MuJoCo, biped_knee.py's host), rod force, chamber
    pressures, Rp, shaft energy."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    t = r["time"]
    fig, ax = plt.subplots(5, 1, figsize=(9, 11), sharex=True)
    ax[0].plot(t, np.degrees(r["wanted"]), color="black", lw=0.8, ls=":", label="wanted")
    ax[0].plot(t, np.degrees(r["angle"]), color="tab:red", label="MuJoCo")
    ax[1].plot(t, r["rod.force"], color="tab:red")
    ax[2].plot(t, r["cylinder.p_a"] / 1e5, color="tab:red", label="p_A")
    ax[2].plot(t, r["cylinder.p_b"] / 1e5, color="tab:purple", label="p_B")
    ax[3].plot(t, r["accumulator.pressure"] / 1e5, color="tab:red", label="MuJoCo")
    ax[3].fill_between(t, 0, 1, where=r["storage.active"] > 0.5, color="tab:red", alpha=0.12,
                       transform=ax[3].get_xaxis_transform(), label="storage.active")
    ax[4].plot(t, r["energy.shaft"], color="tab:red", label="MuJoCo")
    if ref is not None:
        style = dict(color="tab:gray", ls="--", lw=1, label="biped_knee.py")
        ax[0].plot(ref["time"], np.degrees(ref["angle"]), **style)
        ax[3].plot(ref["time"], ref["accumulator.pressure"] / 1e5, **style)
        ax[4].plot(ref["time"], ref["energy.shaft"], **style)
    finish(fig, ax, ["knee flexion [deg]", "rod force [N]", "chamber pressure [bar]", "Rp pressure [bar]",
                     "shaft energy [J]"],
           "Biped knee in MuJoCo, the IEHA FMU (biped_knee, kinematic) coupled at 1 ms, storage in stance",
           out / "mujoco_knee.png")

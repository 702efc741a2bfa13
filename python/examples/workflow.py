#!/usr/bin/python3
"""The whole workflow in Python: simulate a campaign, fine-calibrate on its
sightings, verify on its drive, plot. The same numbers as the command line's
`tcal simulate` -> `tcal fine` -> `tcal verify` on the files (to 1e-9; the
pytest suite checks it).

Usage: PYTHONPATH=build/release/python /usr/bin/python3 python/examples/workflow.py \
           examples/campaign/config.json OUT_DIR
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import tcal  # noqa: E402


def run(config, out_dir):
    # as_written: the columns exactly as `tcal simulate` writes the CSVs.
    campaign = tcal.simulate(config, as_written=True)
    fit = tcal.fine(campaign["calibration"])
    check = tcal.verify(fit.calibration, campaign["verification"])
    os.makedirs(out_dir, exist_ok=True)
    fit.calibration.save(os.path.join(out_dir, "fine.json"))
    fit.write_residuals(os.path.join(out_dir, "residuals.csv"))

    res, s = fit.residuals, campaign["calibration"]
    az = np.mod(s["encoder_az_deg"], 360)
    fig, ax = plt.subplots(1, 3, figsize=(13, 4))
    ax[0].plot(az, res["residual_az_deg"], "o", label="ΔA·cos E")
    ax[0].plot(az, res["residual_el_deg"], "s", label="ΔE")
    ax[0].set(xlabel="encoder azimuth, deg", ylabel="residual, deg", xlim=(0, 360),
              title="fine calibration residuals")
    ax[0].legend()
    ax[1].plot(s["encoder_el_deg"], res["residual_el_deg"], "s", color="C1")
    ax[1].set(xlabel="encoder elevation, deg", ylabel="ΔE, deg", title="vs elevation")
    e_az = check["error_az_deg"] * np.cos(np.radians(check["target_el_deg"]))
    ax[2].plot(e_az, check["error_el_deg"], "o", color="C2")
    ax[2].add_patch(plt.Rectangle((-0.5, -0.5), 1, 1, fill=False, ls="--"))
    ax[2].set(xlabel="error A·cos E, deg", ylabel="error E, deg", aspect="equal",
              title=f"verification: RMS {check['rms_error_deg']:.4f}°, "
                    f"{'PASS' if check['ok'] else 'FAIL'}")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "workflow.png"), dpi=80)
    plt.close(fig)
    return fit, check


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    fit, check = run(sys.argv[1], sys.argv[2])
    a, b, g = fit.calibration.angles_deg
    print(f"alpha {a:+.6f}°, beta {b:+.6f}°, gamma {g:+.6f}°; "
          f"verification RMS {check['rms_error_deg']:.4f}° {'PASS' if check['ok'] else 'FAIL'}")

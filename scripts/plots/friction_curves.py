"""mu against slip distance for several slip rates and normal stresses (talus friction --plot).

Usage: friction_curves.py OUT.png TABLE.csv TITLE
TABLE.csv has the columns d [m], v [m/s], sigma [MPa], mu, as `talus friction` prints them.
"""
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt
import numpy as np


def main(out, table, title):
    data = np.genfromtxt(table, delimiter=",", names=True)
    speeds = np.unique(data["v"])
    stresses = np.unique(data["sigma"])
    # One colour per curve; the line style tells the stresses apart.
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(speeds) * len(stresses)))
    styles = ["-", "--", ":", "-."]
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    for i, v in enumerate(speeds):
        for k, s in enumerate(stresses):
            rows = (data["v"] == v) & (data["sigma"] == s)
            ax.plot(data["d"][rows], data["mu"][rows], styles[k % len(styles)],
                    color=colours[i * len(stresses) + k], label=f"V = {v:g} m/s, sigma = {s:g} MPa")
    ax.set_xlabel("slip distance d [m]")
    ax.set_ylabel("friction coefficient mu [-]")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.set_title(textwrap.fill(title, 100), fontsize=8)
    ax.legend(fontsize=7, ncol=2 if len(speeds) * len(stresses) > 6 else 1)
    fig.tight_layout()
    fig.savefig(out)


if __name__ == "__main__":
    main(*sys.argv[1:4])

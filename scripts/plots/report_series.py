"""Curves of a run's time series for talus report: one line per series.

Usage: report_series.py OUT.png TABLE.csv TITLE XLABEL YLABEL
TABLE.csv: series,x,y (long format, rows of a series in order of x).
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt


def main(out, table, title, xlabel, ylabel):
    series = {}
    with open(table, newline="") as f:
        for r in csv.DictReader(f):
            try:
                series.setdefault(r["series"], ([], []))
                series[r["series"]][0].append(float(r["x"]))
                series[r["series"]][1].append(float(r["y"]))
            except ValueError:
                continue
    fig, ax = plt.subplots(figsize=(7.0, 3.8), dpi=110)
    for name, (x, y) in series.items():
        ax.plot(x, y, lw=1.2, label=name)
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    if 1 < len(series) <= 12:
        ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(out)


if __name__ == "__main__":
    main(*sys.argv[1:])

"""The progress table of a ballast_dem log (docs/output.md, "Standard output"): its rows as dicts
keyed by the header's column names (step, time_s, dt_s, wall_s, steps/s, ETA, cycle, settl_mm,
E_kin_J, residual, contacts, bonds), values as floats ('-' and h:mm:ss ETAs stay strings).

  from progress_log import read_progress
  rows = read_progress("run.log")
"""


HEADERS = {"step", "time_s", "dt_s", "wall_s", "steps/s", "ETA", "cycle", "settl_mm", "E_kin_J", "residual", "contacts", "bonds"}


def _number(word):
    try:
        return float(word)
    except ValueError:
        return None


def read_progress(path):
    header, rows = None, []
    with open(path, errors="replace") as f:
        for line in f:
            words = line.split()
            if words and all(w in HEADERS for w in words):
                header = words
                continue
            if header is None or len(words) != len(header) or _number(words[0]) is None:
                continue
            rows.append({name: (_number(value) if _number(value) is not None else value) for name, value in zip(header, words)})
    return rows

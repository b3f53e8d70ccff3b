"""Readable legend labels for the authors' studies in data/paper/, whose names are the authors'
result folders (tension-perf, static-friction, ...): "paper, 12 V" instead of "tension-perf 12"."""

# study -> how one value of it reads
_VALUE = {
    "tension-perf": "{:g} V",
    "static-friction": "f_c = {:g} m/s²",
    "dynamic-friction": "k_ν = {:g} 1/s",
    "encoder-noise": "σ_θ = {:g} rad",
    "action-noise": "{:g} % action noise",
    "seeds": "seed {:g}",
    "experimental-vs-random": "{} resets",
}


def paper_label(study, value):
    """'paper, 12 V' for ('tension-perf', 12); an unknown study keeps its name."""
    fmt = _VALUE.get(study)
    if fmt is None:
        return f"paper, {study} {value}"
    try:
        return "paper, " + fmt.format(float(value) if "{:g}" in fmt else value)
    except ValueError:
        return f"paper, {study} {value}"

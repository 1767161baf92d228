"""The studies layer: many runs, measured and tabulated.

    accuracy a run bounded pointwise up to its predictability horizon, by its statistics after it; its dt, its check
    bench    work-precision: each engine's time against its error (granlmp bench)
    stress   where integration breaks: dt, impact speed, bead mass, run length (granlmp stress)
    sweep    many variants of a scene in parallel, finished points kept (granlmp sweep)

Every run goes through the engine registry (granlmp.engines); figures are granlmp.plots'.
"""

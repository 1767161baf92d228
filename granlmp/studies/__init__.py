"""The studies layer: many runs, measured and tabulated.

    accuracy the dt a tolerance needs, measured on the scene; every run checked against the reference
    bench    work-precision: each engine's time against its error (granlmp bench)
    stress   where integration breaks: dt, impact speed, bead mass, run length (granlmp stress)
    sweep    many variants of a scene in parallel, finished points kept (granlmp sweep)

Every run goes through the engine registry (granlmp.engines); figures are granlmp.plots'.
"""

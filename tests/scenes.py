"""Small scenes that several test files use."""

from granlmp.model import BeadKind, ChannelLayout, Excitation, Material, Scene, Segment


def light_channel() -> Scene:
    """Light beads (R1/2) in a channel sized for heavy ones: no bead can reach the bottom or top wall."""
    steel = Material("steel", 193e9, 0.3, 7930.0)
    return Scene(name="light-channel", materials=(steel,),
                 kinds=(BeadKind("heavy", 0.0125, "steel"), BeadKind("light", 0.00625, "steel")),
                 layout=ChannelLayout((Segment("light", 6),), chains=1), walls=("bottom", "top", "right"),
                 excitation=Excitation(v0_bar=1e-4))

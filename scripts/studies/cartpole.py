"""Drawing the cart-pole: shared by the trajectory animation and the live viewer."""
from __future__ import annotations

import math

from matplotlib.patches import Rectangle

LENGTH = 9.806 / 4.881653071189049 ** 2  # m, l = g / omega^2 (docs/model.md)
X_MAX = 0.36                              # m, the track limit of the simulated task


def display_angle(theta: float) -> float:
    """theta in [0, 2 pi): upright (pi) in the middle of the axis, the jump at hanging."""
    return theta % (2 * math.pi)


class CartPoleArtist:
    """A cart on its track with the pendulum; update(x, theta) moves it (theta = 0 hanging)."""

    def __init__(self, ax, length: float = LENGTH, x_max: float = X_MAX):
        self.length = length
        ax.set_xlim(-x_max - 0.1, x_max + 0.1)
        ax.set_ylim(-length - 0.08, length + 0.08)
        ax.set_aspect("equal")
        ax.set_yticks([])
        ax.set_xlabel("x [m]")
        ax.plot([-x_max, x_max], [0, 0], color="0.4", lw=2, zorder=1)
        for s in (-1, 1):
            ax.plot([s * x_max] * 2, [-0.03, 0.03], color="#c44e52", lw=3, zorder=1)
        self.w, self.h = 0.08, 0.04
        self.cart = Rectangle((-self.w / 2, -self.h / 2), self.w, self.h, fc="#4c72b0", zorder=2)
        ax.add_patch(self.cart)
        (self.pole,) = ax.plot([0, 0], [0, -length], color="#dd8452", lw=3, zorder=3)
        (self.bob,) = ax.plot([0], [-length], "o", color="#dd8452", ms=7, zorder=4)
        self.text = ax.text(0.02, 0.03, "", transform=ax.transAxes, va="bottom", fontsize=8,
                            family="monospace")

    def update(self, x: float, theta: float, label: str = ""):
        tip_x = x + self.length * math.sin(theta)
        tip_y = -self.length * math.cos(theta)
        self.cart.set_xy((x - self.w / 2, -self.h / 2))
        self.pole.set_data([x, tip_x], [0, tip_y])
        self.bob.set_data([tip_x], [tip_y])
        self.text.set_text(label)
        return self.cart, self.pole, self.bob, self.text

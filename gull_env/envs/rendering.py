"""pygame drawing of GullLanding-v0 (imported only when rendering)."""

from __future__ import annotations

import math

import numpy as np

from .layout import S_ALPHA, S_VX, S_VZ, S_X, S_Z


class Renderer:
    """Water, buoy, trail and a gull glyph pitched at theta = alpha + phi_air."""

    def __init__(self, config, mode: str, fps: float, size=(800, 400)):
        try:
            import pygame
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise ImportError('rendering needs pygame: pip install "gull-landing[render]"') from exc
        self.pygame = pygame
        self.mode, self.fps, self.size = mode, fps, size
        self.config = config
        xb, zb = config.buoy_m
        x0 = min(config.start_m[0], xb - 5.0)
        # world window [m]
        self.x_lo, self.x_hi = x0 - 0.5, xb + 1.5
        self.z_lo = config.water_z_m - 0.4
        self.scale = size[0] / (self.x_hi - self.x_lo)  # [px/m]
        self.screen = None
        self.clock = None
        if mode == "human":
            pygame.init()
            pygame.display.init()
            self.screen = pygame.display.set_mode(size)
            self.clock = pygame.time.Clock()

    def _px(self, x, z):
        return (
            int(round((x - self.x_lo) * self.scale)),
            int(round(self.size[1] - (z - self.z_lo) * self.scale)),
        )

    def draw(self, state, buoy, wind, trail):
        pg = self.pygame
        surf = pg.Surface(self.size)
        surf.fill((205, 228, 245))  # sky
        water_y = self._px(0, self.config.water_z_m)[1]
        pg.draw.rect(surf, (40, 95, 160), pg.Rect(0, water_y, self.size[0], self.size[1] - water_y))
        # buoy: a pole from the water to the top, and the capture circle
        xb, zb = buoy
        top = self._px(xb, zb)
        pg.draw.line(surf, (200, 60, 30), self._px(xb, self.config.water_z_m), top, 6)
        pg.draw.circle(surf, (200, 60, 30), top, 7)
        pg.draw.circle(surf, (120, 120, 120), top, max(2, int(self.config.capture_radius_m * self.scale)), 1)
        if len(trail) > 1:
            pg.draw.lines(surf, (230, 60, 140), False, [self._px(x, z) for x, z in trail], 2)
        # gull: body along the chord, pitched at theta = alpha + phi_air
        x, z, vx, vz, alpha = (state[c] for c in (S_X, S_Z, S_VX, S_VZ, S_ALPHA))
        phi_air = math.atan2(vz - wind[1], vx - wind[0])
        theta = alpha + phi_air
        c, s = math.cos(theta), math.sin(theta)
        chord = 0.25  # drawn length [m], about twice the wing chord for visibility
        pts = [(chord * 0.6, 0.0), (-chord * 0.4, 0.05), (-chord * 0.5, 0.0), (-chord * 0.4, -0.04)]
        poly = [self._px(x + px * c - pz * s, z + px * s + pz * c) for px, pz in pts]
        pg.draw.polygon(surf, (250, 250, 250), poly)
        pg.draw.polygon(surf, (30, 30, 30), poly, 1)
        pg.draw.circle(surf, (30, 30, 30), self._px(x, z), 2)
        if self.mode == "human":
            self.screen.blit(surf, (0, 0))
            pg.event.pump()
            self.clock.tick(self.fps)
            pg.display.flip()
            return None
        return np.transpose(np.array(pg.surfarray.pixels3d(surf)), axes=(1, 0, 2)).copy()

    def close(self):
        if self.screen is not None:
            self.pygame.display.quit()
            self.pygame.quit()
            self.screen = None

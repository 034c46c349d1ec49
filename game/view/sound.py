"""Sound: synthesised with numpy at start-up, played with ``pygame.mixer``, panned and
attenuated by distance from the player (no sound files, nothing downloaded).

:func:`synthesise` makes every clip (footsteps per stance, the guards' barks when one
turns suspicious and when one raises the alarm, the alarm, the exit chime and a quiet
ambience loop) as float arrays; :func:`pan_gains` is where a sound at a floor point
sits in the stereo field of a listener at the player facing the camera's way.
:class:`Sound` plays :class:`umbra.game.view.events.Event` s. Where no audio device
exists (``SDL_AUDIODRIVER=dummy``, or none at all) it is silent and raises nothing:
:attr:`Sound.enabled` says which. pygame is imported inside functions.
"""

from __future__ import annotations

import numpy as np

RATE = 22050
HEAR_DISTANCE = 25.0     # m: farther sounds are not played
REF_DISTANCE = 6.0       # m: a sound this far off plays at half its gain
STEP_GAIN = {"sneak": 0.18, "walk": 0.45, "sprint": 0.9}   # footsteps by stance
AMBIENCE_GAIN = 0.12


def _env(n: int, attack: float, decay: float, rate: int) -> np.ndarray:
    t = np.arange(n) / rate
    return np.minimum(1.0, t / max(attack, 1e-4)) * np.exp(-t / decay)


def _tone(freqs, seconds: float, rate: int, harmonics=(1.0, 0.5, 0.25)) -> np.ndarray:
    """A tone gliding through ``freqs`` (Hz, linear), with a few harmonics."""
    n = int(seconds * rate)
    f = np.interp(np.linspace(0, 1, n), np.linspace(0, 1, len(freqs)), freqs)
    phase = 2 * np.pi * np.cumsum(f) / rate
    return sum(a * np.sin((k + 1) * phase) for k, a in enumerate(harmonics)) / sum(harmonics)


def _lowpass(x: np.ndarray, alpha: float) -> np.ndarray:
    """One-pole low-pass: y[n] = y[n-1] + alpha * (x[n] - y[n-1])."""
    from scipy.signal import lfilter

    return lfilter([alpha], [1.0, alpha - 1.0], x)


def synthesise(rate: int = RATE, seed: int = 7) -> dict[str, np.ndarray]:
    """Every clip as float32 mono samples in [-1, 1] at ``rate`` Hz, by name."""
    rng = np.random.default_rng(seed)
    clips = {}
    for stance, gain in STEP_GAIN.items():
        n = int((0.07 if stance == "sneak" else 0.09) * rate)
        thump = _lowpass(rng.standard_normal(n), 0.25 if stance != "sprint" else 0.4)
        clips[f"step_{stance}"] = gain * thump / np.abs(thump).max() * _env(n, 0.004, 0.025, rate)
    huh = _tone([190, 230, 320], 0.32, rate, (1.0, 0.7, 0.4, 0.2))
    clips["bark_suspicious"] = 0.55 * huh * _env(len(huh), 0.02, 0.14, rate)
    hey = _tone([420, 470, 300], 0.36, rate, (1.0, 0.8, 0.5, 0.3))
    clips["bark_alert"] = 0.8 * hey * _env(len(hey), 0.01, 0.2, rate)
    t = np.arange(int(1.6 * rate)) / rate
    siren = np.sign(np.sin(2 * np.pi * np.where((t * 2.5) % 1 < 0.5, 660, 880) * t)) * 0.5
    clips["alarm"] = 0.5 * _lowpass(siren, 0.3) * np.minimum(1, (1.6 - t) * 4)
    chime = np.concatenate([_tone([f], 0.16, rate) * _env(int(0.16 * rate), 0.005, 0.12, rate)
                            for f in (523.25, 659.25, 783.99)]
                           + [_tone([1046.5], 0.5, rate) * _env(int(0.5 * rate), 0.005, 0.25, rate)])
    clips["exit"] = 0.6 * chime
    n = int(0.05 * rate)   # a lamp switch: a short two-part click
    click = _lowpass(rng.standard_normal(n), 0.6) * _env(n, 0.001, 0.008, rate)
    clips["switch"] = 0.7 * np.concatenate([click, np.zeros(int(0.03 * rate)), 0.6 * click]) \
        / (np.abs(click).max() + 1e-9)
    n = 4 * rate
    wind = np.cumsum(rng.standard_normal(n)) * 0.02      # brown noise: a low rumble
    wind = _lowpass(wind - np.linspace(wind[0], wind[-1], n), 0.05)   # ends meet: it loops
    hum = 0.3 * np.sin(2 * np.pi * 55 * np.arange(n) / rate)
    amb = wind / (np.abs(wind).max() + 1e-9) + hum
    clips["ambience"] = AMBIENCE_GAIN * amb / np.abs(amb).max()
    return {k: np.clip(v, -1, 1).astype(np.float32) for k, v in clips.items()}


def pan_gains(source, listener, yaw: float, gain: float = 1.0) -> tuple[float, float]:
    """(left, right) gains of a sound at floor point ``source`` for a listener at
    ``listener`` facing ``yaw`` (the camera's; right is (-sin yaw, cos yaw) as for the
    keys): equal-power pan by the side it is on, attenuated 1 / (1 + (d / 6 m)^2),
    silent past :data:`HEAR_DISTANCE`."""
    d = np.asarray(source, float) - np.asarray(listener, float)
    dist = float(np.hypot(*d))
    if dist > HEAR_DISTANCE:
        return 0.0, 0.0
    g = gain / (1.0 + (dist / REF_DISTANCE) ** 2)
    pan = 0.0 if dist < 1e-6 else float(np.dot(d / dist, [-np.sin(yaw), np.cos(yaw)]))
    return g * float(np.sqrt((1 - pan) / 2)) * np.sqrt(2), g * float(np.sqrt((1 + pan) / 2)) * np.sqrt(2)


EVENT_CLIPS = {"suspicious": "bark_suspicious", "alert": "bark_alert", "caught": "alarm",
               "escaped": "exit", "switch": "switch"}


class Sound:
    """The game's mixer: silent (``enabled`` False) where no audio device opens.

    Parameters
    ----------
    volume : float
        Master volume 0..1.
    muted : bool
    """

    def __init__(self, volume: float = 0.7, muted: bool = False):
        self.volume, self.muted = float(volume), bool(muted)
        self.enabled = False
        self.reason = ""
        self.clips: dict = {}
        self.ambience = None
        self.played: dict[str, int] = {}   # clips actually started, by name (the game's log)
        try:
            import pygame

            if not pygame.mixer.get_init():
                pygame.mixer.init(frequency=RATE, size=-16, channels=2, buffer=1024)
            rate, _, channels = pygame.mixer.get_init()
            pygame.mixer.set_num_channels(16)
            self.clips = {k: self._make(pygame, v, channels) for k, v in synthesise(rate).items()}
            self.enabled = True
        except Exception as exc:   # pygame.error (no device), or any driver failure: stay silent
            self.reason = str(exc).strip() or type(exc).__name__

    @staticmethod
    def _make(pygame, samples: np.ndarray, channels: int):
        pcm = (samples * 32767).astype(np.int16)
        if channels == 2:
            pcm = np.repeat(pcm[:, None], 2, axis=1)
        return pygame.mixer.Sound(buffer=np.ascontiguousarray(pcm).tobytes())

    @property
    def master(self) -> float:
        return 0.0 if self.muted else self.volume

    def play(self, name: str, left: float = 1.0, right: float = 1.0) -> bool:
        """Play clip ``name`` at these channel gains (times the master volume)."""
        if not self.enabled or self.master <= 0 or max(left, right) <= 1e-3:
            return False
        ch = self.clips[name].play()
        if ch is None:        # every channel busy: drop it
            return False
        ch.set_volume(min(1.0, left * self.master), min(1.0, right * self.master))
        self.played[name] = self.played.get(name, 0) + 1
        return True

    def event(self, e, listener, yaw: float) -> bool:
        """Play what event ``e`` sounds like, placed relative to the listener."""
        if e.kind == "footstep":
            name = f"step_{e.stance}"
        else:
            name = EVENT_CLIPS.get(e.kind)
        if name is None:
            return False
        near = e.kind in ("footstep", "caught", "escaped")   # the player's own sounds: centred
        left, right = (1.0, 1.0) if near else pan_gains(e.pos, listener, yaw)
        return self.play(name, left, right)

    def start_ambience(self) -> None:
        if self.enabled and self.ambience is None:
            self.ambience = self.clips["ambience"].play(loops=-1)
        self.refresh()

    def stop_ambience(self) -> None:
        if self.ambience is not None:
            self.ambience.stop()
            self.ambience = None

    def refresh(self) -> None:
        """Apply a changed volume or mute to the looping ambience."""
        if self.ambience is not None:
            self.ambience.set_volume(self.master)

    def set_volume(self, volume: float) -> None:
        self.volume = float(np.clip(volume, 0.0, 1.0))
        self.refresh()

    def toggle_mute(self) -> bool:
        self.muted = not self.muted
        self.refresh()
        return self.muted

"""One task code for numpy arrays and torch tensors: ``xp = array_namespace(x)``, then ``xp.where(...)``.

For numpy arrays (and plain numbers) the namespace is numpy itself, so the numpy path is the one it
always was. For torch tensors it is :class:`TorchNamespace`: the few numpy functions the tasks use,
with numpy's names and signatures, on torch tensors of the first tensor's device (new arrays in
float64). torch is imported only when a tensor comes. torch's vectorized ``sqrt``, ``pow``, ``tanh``
and ``cos`` round differently from numpy's in the last bit for a fraction of inputs, so the two paths
agree to float64 rounding (a few ulp), not bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from types import ModuleType
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np

if TYPE_CHECKING:
    from football_bench.physics import FlightParams, FlightResult
    from football_bench.physics.torch_engine import TensorFlights, TensorParams

Array = Any
"""A numpy array or a torch tensor: the tasks' outcomes, planes and state maps take either."""
Flights: TypeAlias = "FlightResult | TensorFlights"
"""Flights as the engines return them: numpy (``Engine.fly``) or tensors (``TorchEngine.fly_tensors``)."""
Params: TypeAlias = "FlightParams | TensorParams"
"""Flights' parameters, numpy or tensors; the outcome keeps their ``as_dict()``."""


def is_tensor(x: object) -> bool:
    """Whether ``x`` is a torch tensor (told without importing torch)."""
    return type(x).__module__.startswith("torch") and hasattr(x, "device")


def array_namespace(*arrays: object) -> ModuleType | TorchNamespace:
    """numpy, or the torch namespace of the first tensor among ``arrays``' device."""
    for a in arrays:
        if is_tensor(a):
            return TorchNamespace(a.device)  # type: ignore[attr-defined]
    return np


class TorchNamespace:
    """numpy's names for the torch functions the tasks use, on one device."""

    inf = math.inf
    pi = math.pi

    def __init__(self, device: Any) -> None:
        import torch

        self.torch, self.device = torch, device
        self.linalg = self
        for name in ("abs", "cos", "sin", "sqrt", "tanh", "floor", "hypot", "isnan", "column_stack", "zeros_like"):
            setattr(self, name, getattr(torch, name))

    def asarray(self, x: Any) -> Any:
        """``x`` as a tensor on the device (float64 unless it is one already)."""
        if isinstance(x, self.torch.Tensor):
            return x
        return self.torch.as_tensor(np.asarray(x, dtype=np.float64), device=self.device)

    def zeros(self, shape: int | tuple[int, ...], dtype: Any = None) -> Any:
        dt = self.torch.bool if dtype is bool else self.torch.float64
        return self.torch.zeros(shape, dtype=dt, device=self.device)

    def full(self, shape: int | tuple[int, ...], value: float) -> Any:
        size = (shape,) if isinstance(shape, int) else shape
        return self.torch.full(size, value, dtype=self.torch.float64, device=self.device)

    def where(self, cond: Any, x: Any, y: Any) -> Any:
        return self.torch.where(cond, x, y)

    def maximum(self, a: Any, b: Any) -> Any:
        return self.torch.maximum(self.asarray(a), self.asarray(b))

    def minimum(self, a: Any, b: Any) -> Any:
        return self.torch.minimum(self.asarray(a), self.asarray(b))

    def clip(self, a: Any, low: float, high: float) -> Any:
        return self.torch.clamp(a, low, high)

    def norm(self, x: Any, axis: int, keepdims: bool = False) -> Any:
        """``np.linalg.norm(x, axis=axis)``: the square root of the sum of squares."""
        return self.torch.sqrt((x * x).sum(dim=axis, keepdim=keepdims))

    def select(self, condlist: Sequence[Any], choicelist: Sequence[Any], default: Any = 0) -> Any:
        """``np.select``: the first true condition's choice, else ``default``."""
        out = self.torch.as_tensor(default, device=self.device)
        for cond, choice in zip(reversed(condlist), reversed(choicelist), strict=True):
            out = self.torch.where(cond, choice, out)
        return out

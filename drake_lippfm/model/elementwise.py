"""Element-wise operations on floats, numpy arrays and Drake symbolic Expressions.

A law written with these functions (the adjuster's tick,
:meth:`~drake_lippfm.model.step_law.StepLaw.tick`; the landing law; the
support switch) is one definition evaluated two ways: on floats and numpy
lanes it *is* numpy (each function calls the numpy function or operator the
law used before, so the results are bit for bit numpy's); on symbolic
``Expression``s (scalars or object arrays) it builds the same law as an
expression for Drake's C++ ``SymbolicVectorSystem``, with ``if_then_else``
where numpy selects and Drake's ``min``/``max`` where numpy clips.

Numpy cannot compare or combine object arrays of Expressions (a comparison
asks ``bool`` of a ``Formula``), so comparisons and logic are functions here
too. A law that makes many calls asks once for the :func:`namespace` of its
inputs — :data:`NUMPY` (the numpy functions and operators themselves, no
dispatch per call) or :data:`SYMBOLIC` — and calls its members; single calls
may use the module's functions, which dispatch on their arguments. Two
functions exist for the branches numpy takes to skip work:
:func:`possibly` is ``bool(np.any(b))`` on numpy and always True on
Expressions (both branches must be in the expression), and :func:`count` is
a boolean added as 0/1.
"""

from __future__ import annotations

import functools
import math
import operator

import numpy as np
import pydrake.math as drake_math
from pydrake.symbolic import (
    Expression,
    Formula,
    Variable,
    if_then_else,
)
from pydrake.symbolic import logical_and as _formula_and
from pydrake.symbolic import logical_not as _formula_not
from pydrake.symbolic import logical_or as _formula_or

__all__ = [
    "NUMPY",
    "SYMBOLIC",
    "namespace",
    "absolute",
    "any_of",
    "arcsin",
    "as_array",
    "as_float",
    "as_truth",
    "clip",
    "cos",
    "count",
    "exp",
    "false_like",
    "greater",
    "greater_equal",
    "is_symbolic",
    "isfinite",
    "less",
    "logical_and",
    "logical_not",
    "logical_or",
    "maximum",
    "minimum",
    "possibly",
    "where",
]

_SYMBOLIC = frozenset((Expression, Variable, Formula))
_ARRAY = np.ndarray


def is_symbolic(*values) -> bool:
    """True if any value is a symbolic scalar or an object array (of Expressions)."""
    for v in values:  # exact type tests: the numpy path pays ~0.1 µs a call
        t = type(v)
        if t is _ARRAY:
            if v.dtype.hasobject:
                return True
        elif t in _SYMBOLIC:
            return True
    return False


def _vectorized(fn):
    vectorized = np.vectorize(fn, otypes=[object])

    def apply(*args):
        with np.errstate(invalid="ignore"):  # spurious on object arrays
            return vectorized(*args)

    return apply


def as_array(x):
    """``np.asarray(x)`` (an object array if symbolic)."""
    return np.asarray(x, dtype=object) if is_symbolic(x) else np.asarray(x)


def as_float(x):
    """``np.asarray(x, dtype=float)`` (an object array if symbolic)."""
    return np.asarray(x, dtype=object) if is_symbolic(x) else np.asarray(x, dtype=float)


def as_truth(x):
    """``np.asarray(x, dtype=bool)`` (Formulas kept as they are if symbolic)."""
    return np.asarray(x, dtype=object) if is_symbolic(x) else np.asarray(x, dtype=bool)


def _select(c, a, b):
    if isinstance(c, Formula):
        return if_then_else(c, a, b)
    return a if c else b


def where(c, a, b):
    """``np.where(c, a, b)``; ``if_then_else`` element-wise on Formulas."""
    if is_symbolic(c, a, b):
        return _vectorized(_select)(c, a, b)
    return np.where(c, a, b)


def _compare(op, name):
    def fn(a, b):
        if is_symbolic(a, b):
            return _vectorized(op)(a, b)
        return op(a, b)

    fn.__name__ = name
    fn.__doc__ = f"``a {name} b`` element-wise (a Formula per entry if symbolic)."
    return fn


less = _compare(lambda a, b: a < b, "less")
greater = _compare(lambda a, b: a > b, "greater")
greater_equal = _compare(lambda a, b: a >= b, "greater_equal")


def _and(a, b):
    if isinstance(a, Formula) and isinstance(b, Formula):
        return _formula_and(a, b)
    if isinstance(a, Formula):
        return a if b else Formula.False_()
    if isinstance(b, Formula):
        return b if a else Formula.False_()
    return bool(a) and bool(b)


def _or(a, b):
    if isinstance(a, Formula) and isinstance(b, Formula):
        return _formula_or(a, b)
    if isinstance(a, Formula):
        return Formula.True_() if b else a
    if isinstance(b, Formula):
        return Formula.True_() if a else b
    return bool(a) or bool(b)


def _not(a):
    return _formula_not(a) if isinstance(a, Formula) else not a


def logical_and(a, b):
    """``a & b`` (numpy booleans); conjunction of Formulas if symbolic."""
    return _vectorized(_and)(a, b) if is_symbolic(a, b) else a & b


def logical_or(a, b):
    """``a | b`` (numpy booleans); disjunction of Formulas if symbolic."""
    return _vectorized(_or)(a, b) if is_symbolic(a, b) else a | b


def logical_not(a):
    """``~a`` (numpy booleans); negation of Formulas if symbolic."""
    return _vectorized(_not)(a) if is_symbolic(a) else ~a


def any_of(a, axis=None):
    """``np.any(a, axis)``; the disjunction along ``axis`` if symbolic."""
    if not is_symbolic(a):
        return np.any(a, axis=axis)
    a = np.asarray(a, dtype=object)
    if axis is None:
        return functools.reduce(_or, a.ravel().tolist())
    return functools.reduce(lambda x, y: _vectorized(_or)(x, y), np.moveaxis(a, axis, 0))


def false_like(a):
    """``np.zeros_like(a)`` of booleans (False Formulas if symbolic)."""
    if is_symbolic(a):
        return _vectorized(lambda _: Formula.False_())(np.asarray(a, dtype=object))
    return np.zeros_like(a)


def count(b):
    """A boolean to add as 0/1: ``b`` itself on numpy, ``if_then_else(b, 1, 0)`` if symbolic."""
    return where(b, 1.0, 0.0) if is_symbolic(b) else b


def possibly(b) -> bool:
    """``bool(np.any(b))``; True if symbolic (the expression must hold both branches)."""
    return True if is_symbolic(b) else bool(np.any(b))


def maximum(a, b):
    """``np.maximum``; Drake's ``max`` element-wise if symbolic."""
    return _vectorized(drake_math.max)(a, b) if is_symbolic(a, b) else np.maximum(a, b)


def minimum(a, b):
    """``np.minimum``; Drake's ``min`` element-wise if symbolic."""
    return _vectorized(drake_math.min)(a, b) if is_symbolic(a, b) else np.minimum(a, b)


def clip(v, lower, upper):
    """``np.clip``; ``min(max(v, lower), upper)`` element-wise if symbolic."""
    if is_symbolic(v, lower, upper):
        return _vectorized(lambda x, lo, hi: drake_math.min(drake_math.max(x, lo), hi))(
            v, lower, upper
        )
    return np.clip(v, lower, upper)


def absolute(a):
    """``np.abs``; Drake's ``abs`` element-wise if symbolic."""
    return _vectorized(drake_math.abs)(a) if is_symbolic(a) else np.abs(a)


def isfinite(a):
    """``np.isfinite``; |a| < inf if symbolic (false for NaN too)."""
    if is_symbolic(a):
        return _vectorized(lambda x: drake_math.abs(x) < math.inf)(a)
    return np.isfinite(a)


def arcsin(a):
    """``np.arcsin``; Drake's ``asin`` element-wise if symbolic."""
    return _vectorized(drake_math.asin)(a) if is_symbolic(a) else np.arcsin(a)


def cos(a):
    """``np.cos``; Drake's ``cos`` element-wise if symbolic."""
    return _vectorized(drake_math.cos)(a) if is_symbolic(a) else np.cos(a)


def exp(a):
    """``np.exp``; Drake's ``exp`` element-wise if symbolic."""
    return _vectorized(drake_math.exp)(a) if is_symbolic(a) else np.exp(a)


class _Namespace:
    """The element-wise functions of one scalar kind, as attributes."""

    def __init__(self, **functions):
        self.__dict__.update(functions)


def _identity(b):
    return b


#: The numpy functions and operators themselves (bit for bit numpy's results).
NUMPY = _Namespace(
    as_array=np.asarray,
    as_float=functools.partial(np.asarray, dtype=float),
    as_truth=functools.partial(np.asarray, dtype=bool),
    where=np.where,
    less=operator.lt,
    greater=operator.gt,
    greater_equal=operator.ge,
    logical_and=operator.and_,
    logical_or=operator.or_,
    logical_not=operator.invert,
    any_of=np.any,
    false_like=np.zeros_like,
    count=_identity,
    possibly=lambda b: bool(np.any(b)),
    maximum=np.maximum,
    minimum=np.minimum,
    clip=np.clip,
    absolute=np.abs,
    isfinite=np.isfinite,
    arcsin=np.arcsin,
    cos=np.cos,
    exp=np.exp,
)

#: The same functions on symbolic Expressions (this module's functions).
SYMBOLIC = _Namespace(**{name: globals()[name] for name in vars(NUMPY)})


def namespace(*values) -> _Namespace:
    """:data:`SYMBOLIC` if any value :func:`is_symbolic`, else :data:`NUMPY`."""
    return SYMBOLIC if is_symbolic(*values) else NUMPY

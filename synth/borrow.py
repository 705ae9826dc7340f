"""Borrowed array views for the solvers' inner loops (numba).

numba counts references to every array: each array argument of a compiled
function is increfed on entry and decrefed after its last use, and each
helper inlined at numba level rebinds its arguments the same way. These
are atomic operations on the array's meminfo, and LLVM's pruning of them
fails across the loops and branches of the constraint code, where they
cost more than the constraint maths themselves.

:func:`borrowed` returns the same array (or a tuple, such as a
:class:`synth.pbd.Problem`, with each array member replaced) without a
meminfo: same data, shape, strides and numba type, so every function
compiled for the array serves the view as well, but the reference counting
on it is a null test. A borrowed view owns nothing. It is valid only while
its owner lives, so the rule is: the function that owns the arrays passes
``borrowed(owner)`` straight into a call (the owner outlives the call) and
nothing borrowed is ever returned or stored where it could outlive it.
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["borrowed"]


def _borrow(context, builder, ty, val):
    if isinstance(ty, types.Array):
        ary = context.make_array(ty)(context, builder, value=val)
        ary.meminfo = cgutils.get_null_value(ary.meminfo.type)
        ary.parent = cgutils.get_null_value(ary.parent.type)
        return ary._getvalue()
    if isinstance(ty, types.BaseTuple):
        out = val
        for k, t in enumerate(ty.types):
            out = builder.insert_value(out, _borrow(context, builder, t, builder.extract_value(val, k)), k)
        return out
    # anything else is passed on as a new reference, as numba expects of a function's result (a
    # no-op for scalars; for a string or a list in a tuple it keeps the count right)
    context.nrt.incref(builder, ty, val)
    return val


@intrinsic
def borrowed(typingctx, x):
    """``x`` with its arrays as views that own nothing (see the module's docstring); other values as they are."""

    def codegen(context, builder, sig, args):
        return _borrow(context, builder, sig.args[0], args[0])

    return x(x), codegen

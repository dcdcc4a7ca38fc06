"""Cheaper LLVM work for this package's compiled functions: link-only libraries and cold wrappers.

numba gives each compiled function its own LLVM library, and finishes every library the same way: it
optimises the module, then emits machine code for it (MCJIT), then, for each caller, links a copy of the
optimised module into the caller's library, which is optimised and emitted again. For a chain that
means machine code for every helper and every stage, though only the loop is ever run as machine code:
a ``@helper`` or ``@stage`` is called from compiled code only (a call from Python runs its wrapped
twin, :class:`fuzzy_mujoco.jit.HelperDispatcher`), and its code reaches the loop as LLVM IR, inlined.
Two library kinds cut that work (:func:`compiler`, the dispatchers' ``pipeline_class``):

- :class:`LinkOnlyLibrary` (helpers and stages) emits no machine code, and runs only numba's function
  passes, not its module passes (inlining, the O3 pipeline): the caller's library links it in and runs
  those on the whole, so numba ran them twice on every helper (once per library it is linked through),
  and the first time on code no caller runs as it is. It is cached as its module's bitcode, and a
  cached one loads as IR again (:func:`rebuild`). If anything asks it for the address of a function it
  defines, it is optimised as numba would have and emitted then.
- :class:`ColdWrapperLibrary` (the loop and the other kernels called from Python) compiles numba's
  CPython wrapper, which unboxes the ~70 arrays of a chain's arguments once per chunk, without LLVM's
  optimisation (``optnone``, as ``-O0``), and the loop itself as before. The wrapper is a third of the
  loop library's machine code. The loop's own function is optimised exactly as before.

Neither changes what the loop computes: its IR is the same functions optimised by the same passes, and
LLVM keeps floating-point operations as written (no fast-math), so the series are bit-identical
(tests/test_jit_codegen.py; tests/paper/test_golden.py at 1e-9; the whole ``timeseries.npz`` of direct
and nussbaum, docs/speed.md). One difference in the loop's machine
code remains: numba used to link into the caller a module that MCJIT's code generation had already
prepared for emission (CodeGenPrepare changes the IR in place); it now links the optimised module as it
left the optimiser, so register allocation and constant placement may differ, the arithmetic does not.
Measured in docs/speed.md ("The first run compiles, later runs load").
"""

from __future__ import annotations

import weakref
from typing import Any

from llvmlite import binding as ll
from numba.core import compiler, typed_passes
from numba.core.codegen import JITCodeLibrary
from numba.core.compiler_machinery import register_pass

LINK_ONLY_KIND = "bitcode"
"""The serialised kind of a link-only library: numba's own bitcode kind (numba's JIT caches only ever
write "object"), so another loader still understands the entry (it would emit at load, nothing worse)."""


class ColdWrapperLibrary(JITCodeLibrary):
    """A library whose numba wrappers (CPython and C: the ``wrapper`` and ``cfunc_wrapper`` modules) are
    compiled ``optnone noinline``: called once per chunk, never per step."""

    def add_ir_module(self, ir_module: Any) -> None:
        if getattr(ir_module, "name", "") in ("wrapper", "cfunc_wrapper"):
            for fn in ir_module.functions:
                if not fn.is_declaration:
                    fn.attributes.add("noinline")
                    fn.attributes.add("optnone")
        super().add_ir_module(ir_module)


class _DeferredEnv:
    """``library.codegen`` for a library not yet emitted: numba's ``set_env`` writes the environment
    pointer into the emitted global, so it waits for the emission (numba calls it for every library)."""

    def __init__(self, library: LinkOnlyLibrary) -> None:
        self._library = weakref.proxy(library)

    def set_env(self, env_name: str, env: Any) -> None:
        lib = self._library
        if lib._fm_emitted:
            lib._codegen.set_env(env_name, env)
        else:
            lib._fm_envs.append((env_name, env))

    def __getattr__(self, name: str) -> Any:
        return getattr(self._library._codegen, name)


class LinkOnlyLibrary(ColdWrapperLibrary):
    """A library that only callers' libraries link in: optimised, verified, never emitted unless asked for
    the address of a function it defines (see the module docstring)."""

    def __init__(self, codegen: Any, name: str) -> None:
        super().__init__(codegen, name)
        self._fm_emitted = False
        self._fm_optimised = False
        self._fm_envs: list[tuple[str, Any]] = []
        self._fm_env_proxy = _DeferredEnv(self)

    @property
    def codegen(self) -> Any:
        return self._codegen if self._fm_emitted else self._fm_env_proxy

    def _optimize_final_module(self) -> None:
        # No module passes here: every caller links this module in and optimises it there, inlined, with
        # the same passes; numba ran them here as well, on code no caller runs as it is. _emit runs them.
        pass

    def _finalize_final_module(self) -> None:
        # numba's, less adding the module to the execution engine and emitting it (see _emit)
        self._finalize_dynamic_globals()
        self._verify_declare_only_symbols()
        self._final_module._CPUCodeLibrary__library = weakref.proxy(self)  # numba's object-cache hook key
        self._finalized = True

    def _emit(self) -> None:
        if self._fm_emitted:
            return
        if not self._fm_optimised:  # emitted code is optimised as numba's own would be
            super()._optimize_final_module()
            self._final_module.verify()
            self._fm_optimised = True
        cleanup = self._codegen._add_module(self._final_module)
        if cleanup:
            weakref.finalize(self, cleanup)
        self._finalize_specific()
        self._fm_emitted = True
        codegen: Any = self._codegen  # the JIT codegen (set_env is JITCPUCodegen's)
        for env_name, env in self._fm_envs:
            codegen.set_env(env_name, env)
        self._fm_envs.clear()

    def get_pointer_to_function(self, name: str) -> int:
        self._ensure_finalized()
        fn = _defined(self._final_module, name)
        if fn is None:
            return 0  # what numba answers for a symbol the library does not define (no CPython wrapper)
        self._emit()
        return super().get_pointer_to_function(name)

    def serialize_using_object_code(self) -> tuple[str, str, bytes]:
        if self._fm_emitted:
            return super().serialize_using_object_code()
        self._ensure_finalized()
        return (self.name, LINK_ONLY_KIND, self._final_module.as_bitcode())

    @classmethod
    def from_bitcode(cls, codegen: Any, name: str, data: bytes) -> LinkOnlyLibrary:
        """The library of a cache entry written by :meth:`serialize_using_object_code` (not emitted)."""
        lib = cls(codegen, name)
        lib._final_module = ll.parse_bitcode(data)
        lib._finalize_final_module()
        return lib


def _defined(module: Any, name: str) -> Any:
    try:
        fn = module.get_function(name)
    except NameError:
        return None
    return None if fn.is_declaration else fn


def unserialize_library(codegen: Any, state: tuple) -> Any:
    """numba's ``codegen.unserialize_library``, a link-only entry loaded without emitting it."""
    name, kind, data = state
    if kind == LINK_ONLY_KIND:
        return LinkOnlyLibrary.from_bitcode(codegen, name, data)
    return codegen.unserialize_library(state)


def rebuild(target_context: Any, payload: tuple) -> Any:
    """numba's ``CompileResult._rebuild`` of a cache entry's payload, with :func:`unserialize_library`."""
    libdata, fndesc, env, signature, objectmode, lifted, typeann, reload_init, referenced_envs = payload
    if libdata[1] != LINK_ONLY_KIND:
        return compiler.CompileResult._rebuild(target_context, *payload)
    for fn in reload_init or ():
        fn()
    library = unserialize_library(target_context.codegen(), libdata)
    cfunc = target_context.get_executable(library, fndesc, env)
    make: Any = compiler.CompileResult  # a namedtuple of numba's CR_FIELDS
    cr = make(
        target_context=target_context,
        typing_context=target_context.typing_context,
        library=library,
        environment=env,
        entry_point=cfunc,
        fndesc=fndesc,
        type_annotation=typeann,
        signature=signature,
        objectmode=objectmode,
        lifted=lifted,
        typing_error=None,
        call_helper=None,
        metadata=None,
        reload_init=reload_init,
        referenced_envs=referenced_envs,
    )
    for e in referenced_envs:
        library.codegen.set_env(e.env_name, e)
    return cr


def _lowering(library_class: type) -> type:
    """numba's ``NativeLowering`` pass, with the function's library made of ``library_class``."""

    class Lowering(typed_passes.NativeLowering):
        _name = f"fm_native_lowering_{library_class.__name__.lower()}"

        def run_pass(self, state: Any) -> bool:
            if state.library is None:
                state.library = library_class(state.targetctx.codegen(), state.func_id.func_qualname)
                state.library.enable_object_caching()
            return super().run_pass(state)

    Lowering.__qualname__ = Lowering.__name__ = f"Lowering{library_class.__name__}"
    return register_pass(mutates_CFG=True, analysis_only=False)(Lowering)


def _compiler(library_class: type) -> type:
    lowering = _lowering(library_class)

    class Compiler(compiler.CompilerBase):
        def define_pipelines(self) -> list:
            if self.state.flags.force_pyobject:
                return [compiler.DefaultPassBuilder.define_objectmode_pipeline(self.state)]
            pm = compiler.DefaultPassBuilder.define_nopython_pipeline(self.state)
            pm.passes = [(lowering if p is typed_passes.NativeLowering else p, d) for p, d in pm.passes]
            pm.finalize()
            return [pm]

    Compiler.__qualname__ = Compiler.__name__ = f"Compiler{library_class.__name__}"
    return Compiler


COMPILERS = (_compiler(LinkOnlyLibrary), _compiler(ColdWrapperLibrary))
"""numba's default nopython pipeline whose function's library is a :class:`LinkOnlyLibrary` (helpers and
stages), and one whose library is a :class:`ColdWrapperLibrary` (kernels: the ``pipeline_class`` option)."""

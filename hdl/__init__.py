"""Amaranth RTL of the Gouraud bump-mapping fragment pipeline.

Every width comes from :class:`gbump.model.config.EngineConfig`; the blocks
implement ``gbump.model.spec.fragment.fragment_stage_fixed`` bit for bit.
``docs/rtl.md`` describes the ports, protocol and timing of the top,
:class:`gbump.hdl.top.FragmentPipeline`.
"""

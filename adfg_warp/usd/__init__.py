"""usd stage of adfg-warp: the built-in hands and the objects as UsdPhysics assets that Newton loads.

Modules: ``convert`` (USD writing: ``write_hand_usd``, ``write_object_usd``, ``hand_to_usd``), ``hand_arrays``
(``HandArrays``, derived from the hand's host form, and host FK), ``mass`` (link and object mass properties),
``newton_io`` (loading into a Newton builder and mapping indices back).
"""

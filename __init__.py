"""lampcap: motion capture from coloured lamps, as a Blender extension.

This file is the extension's root module. It imports nothing at module level (pytest and the
batch script load this folder as the package ``lampcap``); Blender calls register/unregister.
"""


def register():
    from . import lampcap_addon

    lampcap_addon.register()


def unregister():
    from . import lampcap_addon

    lampcap_addon.unregister()

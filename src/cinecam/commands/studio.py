"""``cinecam studio``: the interactive studio in the browser (viser).

Type a prompt, pin start / end keyframes by shot words, numbers or a camera gizmo, generate,
play and scrub, look through the camera, compare samples, download any export format; the page
shows how the prompt was read (clauses, warnings) and the camera view at the shot's aspect with
thirds guides and the frame's lens. Binds to
127.0.0.1 unless ``--host`` says otherwise. Only the studio's own page may open its websocket
(the Origin is checked); bound beyond loopback (``--host 0.0.0.0`` serves the network) it also
requires the random token in the URL it prints (``http://HOST:PORT/?token=...``), as Jupyter does.
"""

from __future__ import annotations

from cinecam.errors import InputError


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "studio", help="interactive studio in the browser", description=__doc__.split("\n\n")[0]
    )
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="interface to bind (default 127.0.0.1; beyond loopback the URL needs a token)",
    )
    p.add_argument("--port", type=int, default=8080, help="TCP port (default 8080; 0 = any free)")
    p.add_argument(
        "--model",
        default=None,
        help="shipped model name, run folder or checkpoint (default: shipped)",
    )
    p.add_argument(
        "--max-samples", type=int, default=16, help="cap on samples per request (default 16)"
    )
    p.add_argument(
        "--sampling-config",
        metavar="FILE",
        default=None,
        help="YAML/JSON mapping of sampling settings over the model's (see cinecam generate)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    if not 0 <= args.port <= 65535:
        raise InputError(f"--port must be in [0, 65535], got {args.port}")
    if not 1 <= args.max_samples <= 64:
        raise InputError(f"--max-samples must be in [1, 64], got {args.max_samples}")
    try:
        import viser  # noqa: F401
    except ModuleNotFoundError:
        raise InputError(
            "the studio needs the Python package viser (pip install viser==1.1.1)"
        ) from None
    from cinecam.pipeline import CameraPipeline, SamplingConfig, resolve_model_path
    from cinecam.viz.studio import Studio, StudioConfig

    resolve_model_path(args.model)  # a bad --model fails now, not in the page
    if args.sampling_config:  # and a bad sampling config
        SamplingConfig.from_file(args.sampling_config)
    print("loading the model...")
    from cinecam.commands.generate import cli_cache

    pipe = CameraPipeline.from_pretrained(args.model, cache=cli_cache())
    sampling = None
    if args.sampling_config:
        sampling = SamplingConfig.from_file(args.sampling_config, base=pipe.sampling)
    config = StudioConfig(args.host, args.port, args.max_samples, sampling=sampling)
    studio = Studio(pipe, config)
    print(f"cinecam studio at {studio.url} (Ctrl+C to stop)")
    if studio.token:
        print("anyone with this URL (its token) can use the studio; keep it to yourself")
    try:
        studio.server.sleep_forever()
    finally:
        studio.stop()
    return 0

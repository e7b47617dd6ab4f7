# A shot list for `cinecam sequence examples/shots.yaml -o scene.json`: each shot starts exactly
# where the last one ended (no jump cut). Keys: fps, character_height (metres), transition
# (keyframe, the default, or average), seed, steps, guidance; per shot prompt, duration
# (seconds) or frames, and optional start_keyframe / end_keyframe (x, y, z, px, py as in
# examples/keyframes.yaml).
fps: 30
character_height: 1.8
shots:
  - prompt: The camera orbits around the character. Medium shot.
    duration: 6
    start_keyframe: [0.0, 0.0, 1.0, 0.0, 0.0]
  - prompt: The camera pushes in to a close-up.
    duration: 4
  - prompt: The camera stays still. Close-up, low angle.
    duration: 2

# Keyframes for `cinecam generate --keyframes examples/keyframes.yaml`.
# Each is x, y, z, px, py: the camera in the character's local frame (units of character
# height, origin at the head; +x the character's right, +y up, +z where the character faces)
# and the head's screen position in [-1, 1] (px to the right, py down). Give start, end or both;
# a mapping {x: ..., y: ..., z: ..., px: ..., py: ...} works too.
start: [0.05, 0.0, 0.25, 0.0, 0.0]    # a close-up (0.25 character heights), in front, centred
end: [0.4, 0.2, 1.5, -0.3, 0.0]      # a long shot from the front right, head left of centre

"""Caption templates of the film grammar's moves (data only; slots as in ``templates``).

Every movement sentence names its move unambiguously, with its direction and amount, in crew
words and their common synonyms (push in = dolly in, truck = crab, pedestal = boom = crane = jib,
orbit = arc, top shot = bird's eye, worm's eye). Directions: a truck / pan "left" is the camera's
own left; a tilt "up" turns the view up; an orbit "clockwise" is seen from above (the camera
travels to its own left); a roll "left" turns the camera's top to the left (counter-clockwise
seen from behind the camera, the horizon falls to the right). A zoom changes the focal length
with the camera fixed; a push in moves the camera.
"""

from __future__ import annotations

FILM_MOVEMENT_PHRASES: dict[str, tuple[str, ...]] = {
    "static": (
        "{cam} is static.",
        "{cam} holds on {obj}.",
        "{cam} is locked off.",
        "A static shot of {obj}.",
        "Locked-off shot.",
        "No camera movement.",
    ),
    "push_in": (
        "{cam} pushes in on {obj}.",
        "{cam} dollies in on {obj}.",
        "{cam} dollies in towards {obj}.",
        "A push in on {obj}.",
        "Dolly in.",
        "{cam} tracks in towards {obj}.",
    ),
    "pull_out": (
        "{cam} pulls out from {obj}.",
        "{cam} pulls back from {obj}.",
        "{cam} dollies out from {obj}.",
        "A pull back from {obj}.",
        "Dolly out.",
        "{cam} tracks out.",
    ),
    "truck_left": (
        "{cam} trucks left.",
        "{cam} trucks left past {obj}.",
        "{cam} crabs left.",
        "{cam} slides sideways to its left.",
        "Truck left.",
        "Crab left.",
    ),
    "truck_right": (
        "{cam} trucks right.",
        "{cam} trucks right past {obj}.",
        "{cam} crabs right.",
        "{cam} slides sideways to its right.",
        "Truck right.",
        "Crab right.",
    ),
    "pan_left": (
        "{cam} pans left.",
        "{cam} pans to the left.",
        "{cam} swivels left on the spot.",
        "A pan to the left.",
        "Pan left.",
    ),
    "pan_right": (
        "{cam} pans right.",
        "{cam} pans to the right.",
        "{cam} swivels right on the spot.",
        "A pan to the right.",
        "Pan right.",
    ),
    "tilt_up": (
        "{cam} tilts up.",
        "{cam} tilts upward.",
        "A tilt up.",
        "Tilt up.",
        "{cam} tilts up towards {pos} face.",
    ),
    "tilt_down": (
        "{cam} tilts down.",
        "{cam} tilts downward.",
        "A tilt down.",
        "Tilt down.",
        "{cam} tilts down from {pos} face.",
    ),
    "pedestal_up": (
        "{cam} pedestals up.",
        "{cam} booms up.",
        "{cam} cranes up.",
        "{cam} jibs up.",
        "Pedestal up.",
        "{cam} rises straight up, keeping its angle.",
    ),
    "pedestal_down": (
        "{cam} pedestals down.",
        "{cam} booms down.",
        "{cam} cranes down.",
        "{cam} jibs down.",
        "Pedestal down.",
        "{cam} sinks straight down, keeping its angle.",
    ),
    "orbit": (
        "{cam} orbits {amt} around {obj} {dir}.",
        "{cam} arcs {amt} around {obj} {dir}.",
        "{cam} circles {obj} {dir}, {amt}.",
        "An orbit of {amt} around {obj}, {dir}.",
        "An arc shot, {amt} {dir} around {obj}.",
    ),
    "zoom_in": (
        "{cam} zooms in on {obj}.",
        "{cam} zooms in.",
        "Zoom in.",
        "A zoom in on {obj}; the camera does not move.",
        "The lens zooms in to a longer focal length.",
    ),
    "zoom_out": (
        "{cam} zooms out from {obj}.",
        "{cam} zooms out.",
        "Zoom out.",
        "A zoom out; the camera does not move.",
        "The lens zooms out to a wider focal length.",
    ),
    "dolly_zoom_in": (
        "A dolly zoom: {cam} pushes in while zooming out.",
        "Dolly zoom, pushing in as the lens widens.",
        "A reverse vertigo effect: dolly in, zoom out.",
        "{cam} dollies in and zooms out, keeping {obj} the same size.",
    ),
    "dolly_zoom_out": (
        "A dolly zoom: {cam} pulls out while zooming in.",
        "Dolly zoom, pulling out as the lens tightens.",
        "A vertigo effect: dolly out, zoom in.",
        "{cam} dollies out and zooms in, keeping {obj} the same size.",
    ),
    "dutch": (
        "A dutch angle on {obj}.",
        "{cam} is canted.",
        "A canted angle.",
        "Dutch angle.",
        "A dutch tilt; the horizon is slanted.",
    ),
    "roll_left": (
        "{cam} rolls left.",
        "{cam} rolls counter-clockwise.",
        "A roll to the left.",
        "{cam} rolls left, tipping the horizon.",
    ),
    "roll_right": (
        "{cam} rolls right.",
        "{cam} rolls clockwise.",
        "A roll to the right.",
        "{cam} rolls right, tipping the horizon.",
    ),
    "top_shot": (
        "A top shot of {obj}.",
        "A bird's eye view of {obj}.",
        "Bird's eye view, top shot.",
        "{cam} looks straight down on {obj} from above.",
        "An overhead shot of {obj}.",
    ),
    "worms_eye": (
        "A worm's eye view of {obj}.",
        "Worm's eye shot.",
        "{cam} looks up at {obj} from the ground.",
        "A worm's eye angle, looking steeply up at {obj}.",
    ),
    "truck_push_in_left": (
        "{cam} trucks left and pushes in on {obj}.",
        "{cam} crabs left while dollying in.",
        "A truck left combined with a push in.",
    ),
    "truck_push_in_right": (
        "{cam} trucks right and pushes in on {obj}.",
        "{cam} crabs right while dollying in.",
        "A truck right combined with a push in.",
    ),
    "orbit_boom_up": (
        "{cam} orbits {dir} around {obj} while booming up.",
        "{cam} arcs {dir} and cranes up.",
        "An orbit {dir} combined with a boom up.",
    ),
    "pull_out_tilt_down": (
        "{cam} pulls out and tilts down.",
        "{cam} dollies out while tilting down.",
        "A pull back combined with a tilt down.",
    ),
    "follow": (
        "As {nom} walks forward, the camera follows from behind.",
        "{cam} follows {obj} from behind as {nom} walks.",
        "A following shot behind {obj}.",
        "{cam} tails {obj} as {nom} walks.",
    ),
    "lead": (
        "As {nom} walks forward, the camera leads in front.",
        "{cam} leads {obj}, moving backwards in front of {obj}.",
        "A leading shot in front of {obj} as {nom} walks.",
        "{cam} walks backwards ahead of {obj}.",
    ),
    "track_alongside_left": (
        "As {nom} walks forward, the camera tracks alongside on {pos} left.",
        "{cam} tracks alongside {obj}, on {pos} left.",
        "A side tracking shot, level with {obj} on the left.",
    ),
    "track_alongside_right": (
        "As {nom} walks forward, the camera tracks alongside on {pos} right.",
        "{cam} tracks alongside {obj}, on {pos} right.",
        "A side tracking shot, level with {obj} on the right.",
    ),
    "walk_past": (
        "{Nom} walks past the camera, which stays in place and pans with {obj}.",
        "A static camera; {nom} walks past it.",
        "{cam} stays in place as {nom} walks by.",
        "{Nom} walks past a fixed camera.",
    ),
}
#: Orbit amounts -> the words that name them.
AMOUNT_WORDS: dict[str, tuple[str, ...]] = {
    "quarter": ("a quarter turn", "90 degrees", "a quarter circle"),
    "half": ("a half turn", "180 degrees", "half a circle"),
    "full": ("a full 360", "a full circle", "360 degrees", "all the way"),
}
#: Turning directions of an orbit, as words.
ORBIT_DIRECTION_WORDS: dict[str, tuple[str, ...]] = {
    "clockwise": ("clockwise", "to the left"),
    "counter_clockwise": ("counter-clockwise", "anticlockwise", "to the right"),
}
#: The tilt from the feet to the face (head outside the frame at the start) and back.
FEET_TO_FACE_PHRASES = (
    "{cam} tilts up from {pos} feet to {pos} face.",
    "A tilt up from {pos} feet to {pos} face.",
    "Tilt up from the feet to the face.",
)
FACE_TO_FEET_PHRASES = (
    "{cam} tilts down from {pos} face to {pos} feet.",
    "A tilt down from {pos} face to {pos} feet.",
    "Tilt down from the face to the feet.",
)
HANDHELD_PHRASES = (
    "Handheld camera.",
    "The shot is handheld.",
    "A handheld, slightly shaky camera.",
    "Shot handheld.",
)

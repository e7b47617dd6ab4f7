# Held-out prompt benchmark of the prompt reader (issue 43, item 5).
#
# Written BEFORE the reader's lexicon and apart from the caption tables
# (data/synthetic/templates.py, film_templates.py): other words, other sentence shapes, the way
# people type (no capitals, no full stops, run-ons, imperatives, "we", crew shorthand). Never
# used to write or tune the reader's rules (those are tuned on the development prompts in
# tests/text/test_reader.py). Scored by `python -m benchmarks.reader`.
#
# Each entry: `text` and the properties it names, in the reader's canonical names
# (cinecam.text.reader): movement (one name or a list for a compound move, in the order said),
# direction / amount (orbits), scale_start / scale_end, angle, view, screen_x, screen_y, speed,
# seconds, focal_mm or lens (wide: fov >= 60 deg, tele: fov <= 25 deg), roll (dutch: a held
# roll), handheld. A property not listed is not scored. "dolly_zoom" scores either way round.
#
# `out_of_scope`: prompts with words cinecam cannot act on; every term in `report` must appear
# in the reading's `ignored` or `unsupported` list (none silently replaced), and the listed
# properties are scored as above.
version: 1
prompts:
# --- still camera -------------------------------------------------------------------------
- {text: "hold the frame on her, nothing moves", movement: static}
- {text: "camera stays planted while he talks", movement: static}
- {text: "just a fixed frame of the old man", movement: static}
- {text: "no camera motion at all, tripod shot", movement: static}
- {text: "don't move the camera. medium shot of the girl", movement: static, scale_start: medium}
- {text: "locked frame, wide, we see her whole body", movement: static, scale_start: long}
- {text: "keep the camera still on his face", movement: static, scale_start: close_up}
- {text: "a motionless shot from behind him", movement: static, view: back}
- {text: "sticks shot, eye level, she is left of frame", movement: static, angle: eye_level, screen_x: left}
- {text: "the camera never moves; tight on her eyes", movement: static, scale_start: extreme_close_up}
- {text: "an MCU of the detective, camera does not budge", movement: static, scale_start: medium_close_up}
- {text: "ECU on his eyes", movement: static, scale_start: extreme_close_up}
- {text: "CU, she is on the right", movement: static, scale_start: close_up, screen_x: right}
- {text: "wide shot of the hero standing alone", movement: static, scale_start: long}
- {text: "extreme wide of the lonely figure", movement: static, scale_start: extreme_long}
- {text: "medium shot from a low angle", movement: static, scale_start: medium, angle: low}
- {text: "high angle medium close up, he sits frame left", movement: static, angle: high, scale_start: medium_close_up, screen_x: left}
- {text: "profile shot of her, from her left side", movement: static, view: left}
- {text: "we see him from the right, side on, static", movement: static, view: right}
- {text: "a frontal shot of the boy, centred", movement: static, view: front, screen_x: center}
- {text: "hold on her for six seconds", movement: static, seconds: 6}
- {text: "static, 3 seconds, close on the face", movement: static, seconds: 3, scale_start: close_up}
- {text: "the frame is still as she breathes", movement: static}
- {text: "no movement no zoom just a medium of him", movement: static, scale_start: medium}
- {text: "a portrait close-up with his head high in the frame", movement: static, scale_start: close_up, screen_y: top}
- {text: "lots of room above her head, her face low in frame, static", movement: static, screen_y: bottom}
# --- push in / pull out -------------------------------------------------------------------
- {text: "push in on her face", movement: push_in, scale_end: close_up}
- {text: "move in closer on his face", movement: push_in, scale_end: close_up}
- {text: "dolly toward the woman at the table", movement: push_in}
- {text: "we creep up on him slowly", movement: push_in, speed: slow}
- {text: "ease in towards her", movement: push_in}
- {text: "get nearer to the kid", movement: push_in}
- {text: "slow push to a close up of her eyes", movement: push_in, speed: slow, scale_end: extreme_close_up}
- {text: "dolly in from a wide to a close up", movement: push_in, scale_start: long, scale_end: close_up}
- {text: "push from medium to ECU over 4 seconds", movement: push_in, scale_start: medium, scale_end: extreme_close_up, seconds: 4}
- {text: "travel forward to him until his face fills the screen", movement: push_in, scale_end: close_up}
- {text: "move the camera in on the soldier quickly", movement: push_in, speed: fast}
- {text: "dolly in. low angle. he is frame right", movement: push_in, angle: low, screen_x: right}
- {text: "slowly come closer to her from the front", movement: push_in, speed: slow, view: front}
- {text: "a gentle dolly-in on the sleeping man", movement: push_in, speed: slow}
- {text: "close the distance to her", movement: push_in}
- {text: "track in to an mcu", movement: push_in, scale_end: medium_close_up}
- {text: "we move in until we are tight on his eyes", movement: push_in, scale_end: extreme_close_up}
- {text: "pull back from her face", movement: pull_out, scale_start: close_up}
- {text: "move away from him", movement: pull_out}
- {text: "dolly back to reveal the whole room", movement: pull_out}
- {text: "retreat from the girl slowly", movement: pull_out, speed: slow}
- {text: "back the camera away from the old woman", movement: pull_out}
- {text: "pull out from a close-up to a wide", movement: pull_out, scale_start: close_up, scale_end: long}
- {text: "we drift backwards away from him over six seconds", movement: pull_out, seconds: 6}
- {text: "dolly out fast from his eyes to a medium shot", movement: pull_out, speed: fast, scale_start: extreme_close_up, scale_end: medium}
- {text: "the camera backs off as she cries", movement: pull_out}
- {text: "pull away to an extreme wide", movement: pull_out, scale_end: extreme_long}
- {text: "reverse dolly from the front of him", movement: pull_out, view: front}
- {text: "camera moves back from the man, high angle", movement: pull_out, angle: high}
- {text: "widen by pulling the camera back to a full shot", movement: pull_out, scale_end: long}
# --- truck / crab ---------------------------------------------------------------------------
- {text: "truck left past him", movement: truck_left}
- {text: "truck right along the bar", movement: truck_right}
- {text: "crab left slowly", movement: truck_left, speed: slow}
- {text: "crab to the right while she waits", movement: truck_right}
- {text: "slide the camera sideways to the left", movement: truck_left}
- {text: "move the camera laterally to the right", movement: truck_right}
- {text: "we truck left, medium shot, eye level", movement: truck_left, scale_start: medium, angle: eye_level}
- {text: "trucking right fast across the front of him", movement: truck_right, speed: fast}
- {text: "side step the camera to the right", movement: truck_right}
- {text: "lateral move to the left for 5 seconds", movement: truck_left, seconds: 5}
- {text: "crab shot going right, close-up", movement: truck_right, scale_start: close_up}
# --- pan ------------------------------------------------------------------------------------
- {text: "pan left", movement: pan_left}
- {text: "pan to the right with her", movement: pan_right}
- {text: "swing the camera left to follow him", movement: pan_left}
- {text: "slow pan right across the room", movement: pan_right, speed: slow}
- {text: "whip pan to the left", movement: pan_left, speed: fast}
- {text: "stay in place and rotate to keep the actor in view", movement: pan}
- {text: "the camera turns on its axis to the right", movement: pan_right}
- {text: "panning left, wide shot, from behind her", movement: pan_left, scale_start: long, view: back}
- {text: "pan from right to left", movement: pan_left}
- {text: "pan from left to right over three seconds", movement: pan_right, seconds: 3}
- {text: "quick pan right", movement: pan_right, speed: fast}
# --- tilt -----------------------------------------------------------------------------------
- {text: "tilt up from his feet to his face", movement: tilt_up}
- {text: "tilt down to her hands", movement: tilt_down}
- {text: "tilt the camera upward", movement: tilt_up}
- {text: "slowly tilt down", movement: tilt_down, speed: slow}
- {text: "angle the lens up toward the sky", movement: tilt_up}
- {text: "tilt up to reveal her face", movement: tilt_up}
- {text: "tilt down from her face to her feet", movement: tilt_down}
- {text: "we tilt upwards over 2 seconds", movement: tilt_up, seconds: 2}
- {text: "a tilt down, medium shot", movement: tilt_down, scale_start: medium}
# --- pedestal / boom / crane / jib ----------------------------------------------------------
- {text: "raise the camera", movement: pedestal_up}
- {text: "lower the camera down to his feet level", movement: pedestal_down, angle: low}
- {text: "boom up over the crowd", movement: pedestal_up}
- {text: "crane down to her", movement: pedestal_down}
- {text: "jib up slowly", movement: pedestal_up, speed: slow}
- {text: "pedestal down", movement: pedestal_down}
- {text: "ped up to eye level", movement: pedestal_up, angle: eye_level}
- {text: "the camera goes higher and higher", movement: pedestal_up}
- {text: "sink the camera down to the floor", movement: pedestal_down}
- {text: "elevate the camera above him", movement: pedestal_up}
- {text: "crane up, wide shot, from the front", movement: pedestal_up, scale_start: long, view: front}
- {text: "drop the camera down fast", movement: pedestal_down, speed: fast}
- {text: "boom down from a high angle over 5 seconds", movement: pedestal_down, angle: high, seconds: 5}
- {text: "lift the camera up slowly while she stands there", movement: pedestal_up, speed: slow}
# --- orbit / arc ----------------------------------------------------------------------------
- {text: "we go around her", movement: orbit}
- {text: "circle the hero", movement: orbit}
- {text: "a full 360 around the hero", movement: orbit, amount: full}
- {text: "go all the way around him", movement: orbit, amount: full}
- {text: "a quarter turn around her to the left", movement: orbit, amount: quarter, direction: clockwise}
- {text: "arc halfway around him clockwise", movement: orbit, amount: half, direction: clockwise}
- {text: "orbit 90 degrees counterclockwise", movement: orbit, amount: quarter, direction: counter_clockwise}
- {text: "half orbit around the dancer", movement: orbit, amount: half}
- {text: "arc shot, counter clockwise, slow", movement: orbit, direction: counter_clockwise, speed: slow}
- {text: "revolve round her 180 degrees", movement: orbit, amount: half}
- {text: "move around him from the front to the back", movement: orbit}
- {text: "spin around the girl fast", movement: orbit, speed: fast}
- {text: "a 360 degree orbit over 8 seconds", movement: orbit, amount: full, seconds: 8}
- {text: "arc around to his right a quarter of the way", movement: orbit, amount: quarter, direction: counter_clockwise}
- {text: "orbit her clockwise at eye level", movement: orbit, direction: clockwise, angle: eye_level}
- {text: "circle around the statue, high angle, long shot", movement: orbit, angle: high, scale_start: long}
- {text: "we walk the camera around him in a circle", movement: orbit}
- {text: "anticlockwise arc around her face in close up", movement: orbit, direction: counter_clockwise, scale_start: close_up}
# --- zoom -----------------------------------------------------------------------------------
- {text: "zoom in", movement: zoom_in}
- {text: "zoom out", movement: zoom_out}
- {text: "zoom into his eyes", movement: zoom_in, scale_end: extreme_close_up}
- {text: "slow zoom in on her", movement: zoom_in, speed: slow}
- {text: "crash zoom onto the gun", movement: zoom_in, speed: fast}
- {text: "zoom back out to a wide shot", movement: zoom_out, scale_end: long}
- {text: "punch in on her face", movement: zoom_in, scale_end: close_up}
- {text: "zoom out slowly over 6 seconds", movement: zoom_out, speed: slow, seconds: 6}
- {text: "the lens zooms from a medium to a close up", movement: zoom_in, scale_start: medium, scale_end: close_up}
- {text: "zooming out from his face", movement: zoom_out, scale_start: close_up}
# --- dolly zoom -----------------------------------------------------------------------------
- {text: "dolly zoom on him", movement: dolly_zoom}
- {text: "vertigo shot on the woman", movement: dolly_zoom}
- {text: "a vertigo effect as she realises", movement: dolly_zoom}
- {text: "dolly in while zooming out", movement: dolly_zoom_in}
- {text: "pull back and zoom in at the same time", movement: dolly_zoom_out}
- {text: "the zolly, close up on his face", movement: dolly_zoom, scale_start: close_up}
- {text: "contra zoom on the hero", movement: dolly_zoom}
# --- roll / dutch ---------------------------------------------------------------------------
- {text: "dutch angle close-up", movement: static, scale_start: close_up, roll: dutch}
- {text: "a canted frame of the villain", movement: static, roll: dutch}
- {text: "tilted horizon, dutch, low angle", movement: static, roll: dutch, angle: low}
- {text: "roll the camera to the left", movement: roll_left}
- {text: "roll right slowly", movement: roll_right, speed: slow}
- {text: "barrel roll clockwise", movement: roll_right}
- {text: "the camera rolls counterclockwise as he falls", movement: roll_left}
- {text: "dutch tilt on her, medium shot", movement: static, roll: dutch, scale_start: medium}
# --- top shot / worm's eye ------------------------------------------------------------------
- {text: "bird's eye view, top shot", movement: static, angle: top_shot}
- {text: "overhead shot looking straight down at him", movement: static, angle: top_shot}
- {text: "a god's eye view of the girl", movement: static, angle: top_shot}
- {text: "birds eye of the boxer", movement: static, angle: top_shot}
- {text: "worm's eye view of the giant", movement: static, angle: worms_eye}
- {text: "from the floor looking straight up at her", movement: static, angle: worms_eye}
- {text: "worms eye shot, he is centred", movement: static, angle: worms_eye, screen_x: center}
- {text: "top down shot of her lying on the bed", movement: static, angle: top_shot}
# --- moving character -----------------------------------------------------------------------
- {text: "handheld following shot behind him", movement: follow, handheld: true}
- {text: "follow her down the corridor from behind", movement: follow}
- {text: "we chase him as he walks", movement: follow}
- {text: "tail the man from behind", movement: follow}
- {text: "lead him as he walks toward us", movement: lead}
- {text: "walk backwards in front of her as she comes forward", movement: lead}
- {text: "a leading shot in front of the soldier", movement: lead}
- {text: "track alongside her on her left", movement: track_alongside_left}
- {text: "move beside him on his right as he walks", movement: track_alongside_right}
- {text: "tracking shot alongside the runner, on her right side", movement: track_alongside_right}
- {text: "she walks past the camera", movement: walk_past}
- {text: "he strolls by a fixed camera", movement: walk_past}
- {text: "let her walk past us while we stay put", movement: walk_past}
- {text: "follow him, handheld, medium shot", movement: follow, handheld: true, scale_start: medium}
- {text: "a steadicam follow from behind the girl, slow", movement: follow, speed: slow}
# --- compound moves ---------------------------------------------------------------------------
- {text: "truck right and push in", movement: [truck_right, push_in]}
- {text: "crab left while we dolly in on her", movement: [truck_left, push_in]}
- {text: "orbit her while booming up", movement: [orbit, pedestal_up]}
- {text: "circle clockwise and crane up at the same time", movement: [orbit, pedestal_up], direction: clockwise}
- {text: "pull out and tilt down", movement: [pull_out, tilt_down]}
- {text: "dolly back while tilting the camera down", movement: [pull_out, tilt_down]}
- {text: "push in and pan left", movement: [push_in, pan_left]}
- {text: "boom up and tilt down onto him", movement: [pedestal_up, tilt_down]}
- {text: "slide right then push in to a close up", movement: [truck_right, push_in], scale_end: close_up}
- {text: "push in while zooming in", movement: [push_in, zoom_in]}
- {text: "pan right and tilt up", movement: [pan_right, tilt_up]}
- {text: "orbit left a half turn and pull out", movement: [orbit, pull_out], amount: half, direction: clockwise}
# --- handheld style ---------------------------------------------------------------------------
- {text: "handheld close up of her", movement: static, handheld: true, scale_start: close_up}
- {text: "shaky cam push in", movement: push_in, handheld: true}
- {text: "hand-held, documentary style, pan left", movement: pan_left, handheld: true}
- {text: "on the shoulder, follow him", movement: follow, handheld: true}
# --- lens -------------------------------------------------------------------------------------
- {text: "close-up on an 85mm lens", movement: static, scale_start: close_up, focal_mm: 85}
- {text: "wide angle lens, long shot of the street", movement: static, lens: wide, scale_start: long}
- {text: "shot on a 24mm, push in", movement: push_in, focal_mm: 24}
- {text: "telephoto shot of her face", movement: static, lens: tele, scale_start: close_up}
- {text: "use a 35 mm lens for a medium shot", movement: static, focal_mm: 35, scale_start: medium}
- {text: "long lens, static, she is frame right", movement: static, lens: tele, screen_x: right}
- {text: "fisheye lens on the skater", movement: static, lens: wide}
- {text: "a 50mm medium shot from the front", movement: static, focal_mm: 50, scale_start: medium, view: front}
# --- views, positions, angles in longer run-ons -----------------------------------------------
- {text: "the camera is behind her right shoulder looking at what she sees, static", movement: static, view: right_back}
- {text: "over the shoulder shot from behind him", movement: static, view: back}
- {text: "ots from his left, medium close up", movement: static, view: left_back, scale_start: medium_close_up}
- {text: "three quarter view from her front left, close up", movement: static, view: left_front, scale_start: close_up}
- {text: "front right three-quarter angle on him, wide", movement: static, view: right_front, scale_start: long}
- {text: "from behind and to the left, medium shot, she is on the right of the screen", movement: static, view: left_back, scale_start: medium, screen_x: right}
- {text: "looking up at the boss from below, close up", movement: static, angle: low, scale_start: close_up}
- {text: "looking down on the child from above, wide", movement: static, angle: high, scale_start: long}
- {text: "straight on at his eye line", movement: static, angle: eye_level}
- {text: "camera at the actor, neither up nor down, push in", movement: push_in, angle: eye_level}
- {text: "his face is at the top of the frame and on the left", movement: static, screen_y: top, screen_x: left}
- {text: "she is low in the frame and dead center", movement: static, screen_y: bottom, screen_x: center}
- {text: "put him on the right third of the picture pan left", movement: pan_left, screen_x: right}
- {text: "the boy is framed left of centre, orbit around him counter clockwise", movement: orbit, screen_x: left, direction: counter_clockwise}
- {text: "we start behind him and end up in front of him", movement: orbit}
- {text: "low angle wide shot from the back slowly push in to a medium", movement: push_in, angle: low, scale_start: long, view: back, speed: slow, scale_end: medium}
- {text: "FAST PUSH IN ON HIS EYES!!!", movement: push_in, speed: fast, scale_end: extreme_close_up}
- {text: "Pull.Out.Slowly.", movement: pull_out, speed: slow}
- {text: "crane up;wide;front", movement: pedestal_up, scale_start: long, view: front}
- {text: "pan left...and then hold", movement: pan_left}
- {text: "rise up slowly from a low angle, she is in the middle of the frame", movement: pedestal_up, speed: slow, angle: low, screen_x: center}
- {text: "the camera glides in toward his face, about 3 seconds, eye level, from his right", movement: push_in, seconds: 3, angle: eye_level, view: right, scale_end: close_up}
- {text: "a two second quick truck left", movement: truck_left, seconds: 2, speed: fast}
- {text: "we orbit for ten seconds around her, a full circle", movement: orbit, seconds: 10, amount: full}
- {text: "ten second locked off wide of the house", movement: static, seconds: 10, scale_start: long}
- {text: "slowly drift in to a tight close up from a medium shot at a high angle", movement: push_in, speed: slow, scale_end: close_up, scale_start: medium, angle: high}
- {text: "pan left at normal speed, 4 sec", movement: pan_left, speed: normal, seconds: 4}
- {text: "a steady, unhurried dolly in", movement: push_in}
- {text: "tilt up slowly, low angle, from the front", movement: tilt_up, speed: slow, angle: low, view: front}
- {text: "don't pan, just push in", movement: push_in}
- {text: "no dolly, zoom in instead", movement: zoom_in}
- {text: "without moving the camera, zoom out", movement: zoom_out}
- {text: "not a zoom, a real dolly in", movement: push_in}
- {text: "never cut, stay on her, no camera movement", movement: static}
- {text: "i want the camera to push in on his face", movement: push_in, scale_end: close_up}
- {text: "can you move in closer", movement: push_in}
- {text: "let's pull back from him", movement: pull_out}
- {text: "we should circle round the table", movement: orbit}
- {text: "please truck left", movement: truck_left}
- {text: "could the camera go up", movement: pedestal_up}
- {text: "i'd like a slow tilt down", movement: tilt_down, speed: slow}
out_of_scope:
- {text: "banana spaceship", movement: static, report: [banana spaceship]}
- {text: "rack focus from her to the door", report: [rack focus]}
- {text: "push in on her face with a rack focus", movement: push_in, report: [rack focus]}
- {text: "pull focus to the background", report: [pull focus]}
- {text: "split diopter shot of the two men", report: [split diopter]}
- {text: "two-shot of the couple on the bench", report: [two-shot]}
- {text: "insert of the letter on the table", report: [insert]}
- {text: "drone shot over the city", report: [drone]}
- {text: "slow motion push in on her", movement: push_in, report: [slow motion]}
- {text: "time lapse of the street", report: [time lapse]}
- {text: "a snorricam on the drunk man", report: [snorricam]}
- {text: "tilt shift miniature look", report: [tilt shift]}
- {text: "shallow depth of field close up", scale_start: close_up, report: [depth of field]}
- {text: "lens flare as we pan left", movement: pan_left, report: [lens flare]}
- {text: "cut to a wide shot", report: [cut]}
- {text: "match cut to the moon", report: [match cut]}
- {text: "pan left purple elephant", movement: pan_left, report: [purple elephant]}
- {text: "orbit around the flamingo spaceship", movement: orbit, report: [flamingo spaceship]}
- {text: "zoom in on the glorp", movement: zoom_in, report: [glorp]}
- {text: "push in quickly zxqv", movement: push_in, speed: fast, report: [zxqv]}
- {text: "la cámara se acerca lentamente", report: [cámara, acerca, lentamente]}
- {text: "die kamera fährt zurück", report: [kamera, fährt, zurück]}
- {text: "the camera goes through the window", report: [through the window]}
- {text: "fly through the keyhole", report: [keyhole]}
- {text: "black and white, grainy, close up", scale_start: close_up, report: [black and white, grainy]}
- {text: "slow motion dolly zoom", movement: dolly_zoom, report: [slow motion]}
- {text: "a whip pan into a focus pull", movement: pan, report: [focus pull]}
- {text: "a crowd of people walk past", report: [crowd]}
- {text: "follow the car down the road", movement: follow, report: [car]}
- {text: "steady push in on the dog", movement: push_in, report: [dog]}
- {text: "reverse shot of the other actor", report: [reverse shot]}
- {text: "a long take with a rack focus and a crash zoom", movement: zoom_in, report: [long take, rack focus]}
- {text: "use a 400mm lens", report: [400mm]}
- {text: "a 2mm lens", report: [2mm]}
- {text: "dutch angle of 95 degrees", report: [95 degrees]}
- {text: "orbit five full turns", movement: orbit, report: [five full turns]}
- {text: "hold for 90 seconds", movement: static, report: [90 seconds]}
- {text: "push in to her shoes", movement: push_in, report: [shoes]}
- {text: "vertigo zoom then an iris out", movement: dolly_zoom, report: [iris out]}
- {text: "a spiral shot upward through the staircase", report: [spiral, staircase]}
- {text: "picture in picture of her", report: [picture in picture]}

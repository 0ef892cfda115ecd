-- A small playable scene in Lua alone: walk through a normal-mapped brick room carrying a lamp.
--
--   relief view examples/walk_room.lua
--
-- W/S walk forwards and back, A/D step sideways, the left and right arrows turn, L switches the
-- lamp between warm and cool, and the mouse's x over the window turns too while the right button
-- is held. The bricks' bevels catch the lamp as you pass. Under `relief render` nothing is pressed,
-- so the picture is the first frame: standing in the doorway, looking down the room.

local bricks = relief.material{
  diffuse_texture = relief.texture.brick_diffuse(),
  normal_texture = relief.texture.brick_normal(),
  normal_mode = "tangent",
  specular = rgb(0.35, 0.35, 0.35),
  shininess = 28,
}
local floor_material = relief.material{
  diffuse_texture = relief.texture.brick_diffuse(),
  normal_texture = relief.texture.brick_normal(),
  normal_mode = "tangent",
  diffuse = rgb(0.55, 0.55, 0.6),
  specular = rgb(0.2, 0.2, 0.2),
  shininess = 16,
}

-- The room: 8 long (along −Z), 5 wide, 3 high; quads face +Z before they are turned.
local LENGTH, WIDTH, HEIGHT = 8, 5, 3
local function panel(name, w, h, position, rotation, material)
  local p = relief.model{ name = name, mesh = relief.mesh.quad(w, h), material = material }
  p.position = position
  p.rotation = rotation
  return p
end
local X, Y = vec3(1, 0, 0), vec3(0, 1, 0)
panel("floor", WIDTH, LENGTH, vec3(0, 0, -LENGTH / 2), quat.from_axis_angle(X, -math.pi / 2), floor_material)
panel("ceiling", WIDTH, LENGTH, vec3(0, HEIGHT, -LENGTH / 2), quat.from_axis_angle(X, math.pi / 2), floor_material)
panel("far wall", WIDTH, HEIGHT, vec3(0, HEIGHT / 2, -LENGTH), quat(), bricks)
panel("near wall", WIDTH, HEIGHT, vec3(0, HEIGHT / 2, 0), quat.from_axis_angle(Y, math.pi), bricks)
panel("left wall", LENGTH, HEIGHT, vec3(-WIDTH / 2, HEIGHT / 2, -LENGTH / 2), quat.from_axis_angle(Y, math.pi / 2), bricks)
panel("right wall", LENGTH, HEIGHT, vec3(WIDTH / 2, HEIGHT / 2, -LENGTH / 2), quat.from_axis_angle(Y, -math.pi / 2), bricks)

-- A pillar to walk around, so the lamp throws light across its corners.
local pillar = relief.model{ name = "pillar", mesh = relief.mesh.cube(0.6), material = bricks }
pillar.position = vec3(0.8, HEIGHT / 2, -4.5)
pillar.scale = vec3(1, 5, 1)

local eye = relief.camera{ name = "eye", position = vec3(0, 1.6, -0.6), target = vec3(0, 1.4, -5), fov = math.rad(70) }
local lamp = relief.point_light{
  name = "carried lamp", color = rgb(1.0, 0.8, 0.55), intensity = 1.6, ambient = 0.03,
  attenuation = vec3(1, 0.35, 0.3),
}
relief.point_light{ name = "far glow", position = vec3(-1.5, 2.6, -7.4), color = rgb(0.3, 0.4, 0.7), intensity = 0.6 }

local player = { x = 0, z = -0.6, heading = 0 } -- heading: radians, 0 looks down −Z
local WALK, TURN, MARGIN = 2.2, 1.8, 0.35 -- units per second, radians per second, wall clearance
local warm = true
local last_mouse_x = nil

function on_key(key, pressed)
  if key == "l" and pressed then
    warm = not warm
    lamp.color = warm and rgb(1.0, 0.8, 0.55) or rgb(0.55, 0.75, 1.0)
  end
end

function on_mouse_move(x, _)
  if relief.input.button_down("right") and last_mouse_x then
    player.heading = player.heading - (x - last_mouse_x) * 0.005
  end
  last_mouse_x = x
end

local function clamp(v, lo, hi) return math.max(lo, math.min(hi, v)) end

local function place()
  local fx, fz = -math.sin(player.heading), -math.cos(player.heading)
  eye.position = vec3(player.x, 1.6, player.z)
  eye:look_at(vec3(player.x + fx, 1.45, player.z + fz))
  -- Held a little ahead and to the right, as a lamp in a hand would be.
  lamp.position = vec3(player.x + 0.35 * fx - 0.25 * fz, 1.35, player.z + 0.35 * fz + 0.25 * fx)
end

function update(dt, _)
  local key = relief.input.key_down
  if key("left") then player.heading = player.heading + TURN * dt end
  if key("right") then player.heading = player.heading - TURN * dt end
  local forward = (key("w") and 1 or 0) - (key("s") and 1 or 0)
  local side = (key("d") and 1 or 0) - (key("a") and 1 or 0)
  local fx, fz = -math.sin(player.heading), -math.cos(player.heading)
  -- Right of the heading is (−fz, fx).
  player.x = clamp(player.x + (fx * forward - fz * side) * WALK * dt, -WIDTH / 2 + MARGIN, WIDTH / 2 - MARGIN)
  player.z = clamp(player.z + (fz * forward + fx * side) * WALK * dt, -LENGTH + MARGIN, -MARGIN)
  place()
end
place()

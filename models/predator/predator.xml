<!-- One predator particle (template; {{name}} is "predator<i>"). Two slide
     joints in the plane, no actuator: seac drives the slides with MPE's
     per-step velocity update (predator_prey/README.md). -->
<body name="{{name}}">
  <joint name="{{name}}_x" axis="1 0 0"/>
  <joint name="{{name}}_y" axis="0 1 0"/>
  <geom name="{{name}}" class="predator"/>
  <site name="{{name}}_centre" class="centre"/>
</body>

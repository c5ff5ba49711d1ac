<!-- One prey particle (template; {{name}} is "prey<i>"). Two slide joints in
     the plane, no actuator: seac drives the slides with MPE's per-step
     velocity update, the action chosen by the prey policy. -->
<body name="{{name}}">
  <joint name="{{name}}_x" axis="1 0 0"/>
  <joint name="{{name}}_y" axis="0 1 0"/>
  <geom name="{{name}}" class="prey"/>
  <site name="{{name}}_centre" class="centre"/>
</body>

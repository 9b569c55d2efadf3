<scene version="3.0.0">
	<!-- a 16x8 environment map, turned, over a mirror ball and a diffuse ball on a floor: the
	     sky seen directly, in the mirror (its bilinear texels) and as light (its sampling) -->
	<default name="spp" value="64"/>
	<default name="res" value="32"/>
	<integrator type="path"/>
	<sensor type="perspective">
		<float name="fov" value="50"/>
		<transform name="to_world">
			<lookat origin="0, 1.5, 6" target="0, 1, 0" up="0, 1, 0"/>
		</transform>
		<sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
		<film type="hdrfilm">
			<integer name="width" value="$res"/>
			<integer name="height" value="$res"/>
			<rfilter type="box"/>
		</film>
	</sensor>
	<shape type="rectangle">
		<transform name="to_world"><scale value="2.5"/><rotate x="1" angle="-90"/></transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="-1.1" y="1" z="0"/>
		<float name="radius" value="1"/>
		<bsdf type="conductor"/>
	</shape>
	<shape type="sphere">
		<point name="center" x="1.1" y="1" z="0"/>
		<float name="radius" value="1"/>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
	</shape>
	<emitter type="envmap">
		<string name="filename" value="sky.exr"/>
		<float name="scale" value="1.5"/>
		<transform name="to_world"><rotate y="1" angle="60"/><rotate x="1" angle="20"/></transform>
	</emitter>
</scene>

<scene version="3.0.0">
	<!-- a spot light (cutoff 25, beam 15 degrees: the edge fades linearly in angle) on a floor and sphere -->
	<default name="spp" value="64"/>
	<default name="res" value="32"/>
	<integrator type="path"/>
	<sensor type="perspective">
		<float name="fov" value="40"/>
		<transform name="to_world">
			<lookat origin="0, 2, 6" target="0, 0.5, 0" up="0, 1, 0"/>
		</transform>
		<sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
		<film type="hdrfilm">
			<integer name="width" value="$res"/>
			<integer name="height" value="$res"/>
			<rfilter type="box"/>
		</film>
	</sensor>
	<shape type="rectangle">
		<transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.6, 0.5"/></bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0" y="1" z="0"/>
		<float name="radius" value="1"/>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>
	</shape>
	<emitter type="spot">
		<transform name="to_world"><lookat origin="1, 4, 2" target="0, 0, 0" up="0, 1, 0"/></transform>
		<rgb name="intensity" value="40, 35, 30"/>
		<float name="cutoff_angle" value="25"/>
		<float name="beam_width" value="15"/>
	</emitter>
</scene>

<scene version="3.0.0">
	<!-- a projector casting a 6x4 slide on a wall (its fov across the width, the height by the image's proportions), and a spot casting a texture through its cone onto the floor -->
	<default name="spp" value="64"/>
	<default name="res" value="32"/>
	<integrator type="path"/>
	<sensor type="perspective">
		<float name="fov" value="50"/>
		<transform name="to_world">
			<lookat origin="0, 2, 6" target="0, 1, 0" up="0, 1, 0"/>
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
		<bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world"><scale value="4"/><translate y="2" z="-2"/></transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>
	</shape>
	<emitter type="projector">
		<transform name="to_world"><lookat origin="1, 1.5, 4" target="0, 1.5, -2" up="0, 1, 0"/></transform>
		<float name="fov" value="35"/>
		<float name="scale" value="3"/>
		<texture type="bitmap" name="irradiance">
			<string name="filename" value="slide.png"/>
			<string name="filter_type" value="nearest"/>
		</texture>
	</emitter>
	<emitter type="spot">
		<transform name="to_world"><lookat origin="-1, 3, 1" target="-0.5, 0, 1" up="1, 0, 0"/></transform>
		<rgb name="intensity" value="12, 12, 12"/>
		<float name="cutoff_angle" value="35"/>
		<float name="beam_width" value="25"/>
		<texture type="bitmap" name="texture">
			<string name="filename" value="texels.png"/>
			<string name="filter_type" value="nearest"/>
		</texture>
	</emitter>
	<emitter type="constant"><rgb name="radiance" value="0.05, 0.05, 0.05"/></emitter>
</scene>

<scene version="3.0.0">
	<!-- a normal map bending the shading normal of a diffuse card, without flipping the normals that face away from the viewer or the shadowing term (flip_invalid_normals and use_shadowing_function false) -->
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
	<shape type="rectangle">
		<transform name="to_world"><scale x="1.2" y="1.2"/><rotate x="1" angle="-20"/><translate y="1.2"/></transform>
		<bsdf type="normalmap">
			<boolean name="flip_invalid_normals" value="false"/>
			<boolean name="use_shadowing_function" value="false"/>
			<texture type="bitmap" name="normalmap">
				<string name="filename" value="bumps.png"/>
				<boolean name="raw" value="true"/>
				<string name="filter_type" value="nearest"/>
			</texture>
			<bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>
		</bsdf>
	</shape>
	<emitter type="constant"><rgb name="radiance" value="0.3, 0.3, 0.3"/></emitter>
	<shape type="rectangle">
		<transform name="to_world"><scale value="0.75"/><rotate x="1" angle="90"/><translate x="1" y="3.5"/></transform>
		<emitter type="area"><rgb name="radiance" value="8, 8, 7"/></emitter>
	</shape>
</scene>
